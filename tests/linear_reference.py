"""Independent pure-NumPy reference for the linear Delta (three vertical rails).

Written from the conventions of docs/linear-delta.md only, never from the
generated code, with other methods than the kernels:

* inverse kinematics: the carriage height from the horizontal distance of B_i
  to rail i, in the base frame (no chain frames);
* forward kinematics: Newton iteration on the three closures, started below
  the carriages (no sphere circumcentre);
* velocities: central differences of the Newton fk with one Richardson step.

Parameters in the order of LINEAR_PARAM_NAMES; states broadcast over leading
axes (..., 3); NaN where there is no solution, never a warning.
"""

from __future__ import annotations

import numpy as np

LINEAR_PARAM_NAMES = ("r_a", "r_b", "l_b", "m_plate", "m_payload", "m_forearm",
                      "m_carriage", "r_forearm", "g")
PHI = np.array([0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0])
_DIRS = np.stack([np.cos(PHI), np.sin(PHI), np.zeros(3)], axis=-1)  # (3 chains, 3)


def unpack(p):
    """The nine parameters as a dict of floats."""
    p = tuple(float(v) for v in p)
    if len(p) != 9:
        raise ValueError(f"expected 9 parameters, got {len(p)}")
    return dict(zip(LINEAR_PARAM_NAMES, p))


def lumped(p):
    """(m_c, m_nt): carriage m_carriage + r m_forearm, plate m_plate + m_payload + 3 (1 - r) m_forearm."""
    v = unpack(p)
    r = v["r_forearm"]
    return (v["m_carriage"] + r * v["m_forearm"],
            v["m_plate"] + v["m_payload"] + 3.0 * (1.0 - r) * v["m_forearm"])


def plate_joints(p, x):
    """B_i = X + Rz(phi_i)[r_b, 0, 0] (..., 3 chains, 3)."""
    return np.asarray(x, dtype=float)[..., None, :] + unpack(p)["r_b"] * _DIRS


def carriages(p, q):
    """C_i = Rz(phi_i)[r_a, 0, q_i] (..., 3 chains, 3)."""
    q = np.asarray(q, dtype=float)
    rail = np.broadcast_to(unpack(p)["r_a"] * _DIRS, q.shape[:-1] + (3, 3)).copy()
    rail[..., 2] = q
    return rail


def ik(p, x):
    """q_i = z + sqrt(l_b^2 - d_i^2), d_i the horizontal distance of B_i from rail i (..., 3)."""
    b = plate_joints(p, x)
    horizontal = b[..., :2] - unpack(p)["r_a"] * _DIRS[:, :2]
    d2 = np.sum(horizontal ** 2, axis=-1)
    with np.errstate(invalid="ignore"):
        return np.asarray(x, dtype=float)[..., 2:3] + np.sqrt(unpack(p)["l_b"] ** 2 - d2)


def s_vectors(p, q, x):
    """s_i = B_i - C_i (..., 3 chains, 3)."""
    return plate_joints(p, x) - carriages(p, q)


def fk_newton(p, q, iterations=60):
    """The lower plate position by Newton on |B_i - C_i|^2 = l_b^2, started below every
    carriage (..., 3); NaN where it does not converge (the spheres do not meet).  A
    carriage may sit below the plate there (past a forearm perpendicular to its rail)."""
    q = np.asarray(q, dtype=float)
    l_b = unpack(p)["l_b"]
    x = np.zeros(q.shape)
    x[..., 2] = np.min(q, axis=-1) - 0.7 * l_b
    with np.errstate(all="ignore"):
        for _ in range(iterations):
            s = s_vectors(p, q, x)
            f = np.sum(s * s, axis=-1) - l_b ** 2
            step = np.linalg.solve(2.0 * s, f[..., None])[..., 0]
            x = x - step
        s = s_vectors(p, q, x)
        bad = ~(np.abs(np.sum(s * s, axis=-1) - l_b ** 2).max(axis=-1) < 1e-10 * l_b ** 2)
    x[bad] = np.nan
    return x


def jacobian_fd(p, q, h=1e-5):
    """dX/dq by central differences of fk_newton with one Richardson step (..., 3, 3)."""
    q = np.asarray(q, dtype=float)

    def diff(step):
        cols = [(fk_newton(p, q + step * e) - fk_newton(p, q - step * e)) / (2 * step)
                for e in np.eye(3)]
        return np.stack(cols, axis=-1)
    return (4.0 * diff(h / 2) - diff(h)) / 3.0


def kinetic_energy(p, q, qd):
    """T = m_c |q-dot|^2 / 2 + m_nt |X-dot|^2 / 2, X-dot = J q-dot by differences (J)."""
    m_c, m_nt = lumped(p)
    xd = np.einsum("...ij,...j->...i", jacobian_fd(p, q), qd)
    return 0.5 * m_c * np.sum(np.asarray(qd) ** 2, axis=-1) + 0.5 * m_nt * np.sum(xd ** 2, axis=-1)


def potential_energy(p, q, z):
    """V = m_c g sum q_i + m_nt g z (J)."""
    m_c, m_nt = lumped(p)
    g = unpack(p)["g"]
    return m_c * g * np.sum(q, axis=-1) + m_nt * g * np.asarray(z)


def sing_type1(p, q, x):
    """min_i |s_i . e_z| / l_b, the cosine between forearm and rail (...)."""
    return np.min(np.abs(s_vectors(p, q, x)[..., 2]), axis=-1) / unpack(p)["l_b"]


def sing_type2(p, q, x):
    """|det[s_1 s_2 s_3]| / l_b^3 (...)."""
    return np.abs(np.linalg.det(s_vectors(p, q, x))) / unpack(p)["l_b"] ** 3
