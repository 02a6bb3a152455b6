"""Independent NumPy reference of the four-axis Delta (nothing from the generator).

Written from the conventions' description of the fourth axis: the shaft's
base joint at B_s = (0, 0, h_shaft), its plate joint at X, the upper tube's
centre at B_s + u l_u / 2, the lower tube's at X - u l_l / 2, u the unit
direction from B_s to X; each tube a uniform slender rod (no inertia about
its own axis), T = m |G-dot|^2 / 2 + m l^2 |u-dot|^2 / 24, V = m g G_z; the
fourth axis T = (i_motor4 + i_tool) q_4-dot^2 / 2, psi = q_4.  Every rate is
a central difference in time, every Jacobian a central difference of the
reference Newton FK (reference.py): the kernels' closed forms appear nowhere.
States are (..., 4); p is the 19-tuple.
"""

from __future__ import annotations

import numpy as np

import reference as ref

SHAFT_PARAM_NAMES = ("i_motor4", "i_tool", "m_shaft_upper", "l_shaft_upper",
                     "m_shaft_lower", "l_shaft_lower", "h_shaft")


def unpack4(p4):
    """The nineteen parameters as a dict (the rotary twelve by ``ref.unpack``)."""
    p4 = tuple(float(v) for v in p4)
    if len(p4) != 19:
        raise ValueError(f"p4 has {len(p4)} entries, expected 19")
    return ref.unpack(p4[:12]) | dict(zip(SHAFT_PARAM_NAMES, p4[12:]))


def direction(v, x):
    """u (..., 3): unit vector from the base joint to the plate position x (..., 3)."""
    d = np.asarray(x, dtype=float) - np.array([0.0, 0.0, v["h_shaft"]])
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def centres(v, x):
    """(G_upper, G_lower), each (..., 3)."""
    u = direction(v, x)
    return (np.array([0.0, 0.0, v["h_shaft"]]) + u * v["l_shaft_upper"] / 2,
            np.asarray(x) - u * v["l_shaft_lower"] / 2)


def shaft_kinetic(v, x, xd, rel_step=1e-5):
    """T of both tubes (...,): rates by central differences along X(t) = x + t xd, the
    step moving X by rel_step |x| (truncation ~ rel_step^2, rounding ~ eps / rel_step)."""
    x, xd = np.asarray(x, dtype=float), np.asarray(xd, dtype=float)
    speed = np.linalg.norm(xd, axis=-1, keepdims=True)
    h = rel_step * np.linalg.norm(x, axis=-1, keepdims=True) / np.where(speed > 0, speed, 1.0)

    def rate(f):
        return (f(x + h * xd) - f(x - h * xd)) / (2 * h)
    g_u = rate(lambda y: centres(v, y)[0])
    g_l = rate(lambda y: centres(v, y)[1])
    u_dot = rate(lambda y: direction(v, y))
    spin = (v["m_shaft_upper"] * v["l_shaft_upper"] ** 2
            + v["m_shaft_lower"] * v["l_shaft_lower"] ** 2) / 24
    return (0.5 * v["m_shaft_upper"] * np.sum(g_u * g_u, -1)
            + 0.5 * v["m_shaft_lower"] * np.sum(g_l * g_l, -1) + spin * np.sum(u_dot * u_dot, -1))


def shaft_potential(v, x):
    """V of both tubes (...,)."""
    g_u, g_l = centres(v, x)
    return v["g"] * (v["m_shaft_upper"] * g_u[..., 2] + v["m_shaft_lower"] * g_l[..., 2])


def shaft_metric(v, x):
    """A_s (..., 3, 3) with T_s = X-dot^T A_s X-dot / 2, by polarisation of shaft_kinetic."""
    x = np.asarray(x, dtype=float)
    return ref.quadratic_form_matrix(lambda xd: shaft_kinetic(v, x, xd), x.shape[:-1], 3)


def fk4(p4, q):
    """(X, psi) (..., 4) by the reference Newton FK, psi = q_4."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([ref.fk_newton(tuple(p4[:12]), q[..., :3]), q[..., 3:]], axis=-1)


def jacobian_fd4(p4, q, h=1e-6):
    """J (..., 3, 3) of the rotary part, central differences of the reference FK."""
    q = np.asarray(q, dtype=float)
    return ref.jacobian_fd(lambda qq: ref.fk_newton(tuple(p4[:12]), qq), q[..., :3], h)


def kinetic4(p4, q, qd):
    """T(q, q-dot) (...,) of the four-axis robot: Codourey's lumped bodies, both tubes and
    the fourth axis, with X-dot = J q-dot from the reference FK."""
    v = unpack4(p4)
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    jac = jacobian_fd4(p4, q)
    xd = np.einsum("...ij,...j->...i", jac, qd[..., :3])
    x = ref.fk_newton(tuple(p4[:12]), q[..., :3])
    return (ref.kinetic_energy(tuple(p4[:12]), qd[..., :3], jac) + shaft_kinetic(v, x, xd)
            + 0.5 * (v["i_motor4"] + v["i_tool"]) * qd[..., 3] ** 2)


def potential4(p4, q):
    """V(q) (...,): the lumped bodies' and both tubes' (the fourth axis has none)."""
    v = unpack4(p4)
    q = np.asarray(q, dtype=float)
    x = ref.fk_newton(tuple(p4[:12]), q[..., :3])
    return ref.potential_energy(tuple(p4[:12]), q[..., :3], x[..., 2]) + shaft_potential(v, x)


def mass_matrix4(p4, q):
    """M (..., 4, 4) by polarisation of kinetic4."""
    q = np.asarray(q, dtype=float)
    return ref.quadratic_form_matrix(lambda qd: kinetic4(p4, q, qd), q.shape[:-1], 4)


def gravity4(p4, q, h=1e-5):
    """g = dV/dq (..., 4) by central differences of potential4."""
    q = np.asarray(q, dtype=float)
    return np.stack([ref.central_diff(lambda qq: potential4(p4, qq), q, np.eye(4)[k], h)
                     for k in range(4)], axis=-1)
