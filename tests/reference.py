"""Independent pure-NumPy reference for the Delta conventions.

Written from the conventions (docs/model.md) only, never from the generated
code, so that the tests compare two implementations that share nothing but the
conventions.  Methods are deliberately different from the usual closed forms:

* forward kinematics: Newton iteration on the three closure equations, started
  below the elbows (no sphere circumcentre, no trilateration);
* inverse kinematics: the tan(theta/2) quadratic of the thesis (rodriguez2012,
  eq. 1.11) through the mapping theta_i = -q_i, beta_i = phi_i, L = r_a,
  l = r_b, b = l_a, a = l_b;
* Jacobians: central differences (with one Richardson step) of a given ``fk``.

Everything broadcasts over leading axes: states are ``(..., 3)``.  Nothing
here prints floating-point warnings (``np.errstate``) and nothing raises for an
unreachable state: the result is NaN there.
"""

from __future__ import annotations

import numpy as np

PARAM_NAMES = (
    "r_a", "r_b", "l_a", "l_b",
    "m_plate", "m_payload", "m_forearm", "m_arm", "m_elbow", "i_motor",
    "r_forearm", "g",
)

#: phi_i of arm i: {R_i} is {R} rotated about z by phi_i (conventions, "Frames").
PHI = np.array([0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0])
_C, _S = np.cos(PHI), np.sin(PHI)


def unpack(p):
    """The twelve parameters as a dict of floats (conventions order)."""
    p = tuple(float(v) for v in p)
    if len(p) != 12:
        raise ValueError(f"expected 12 parameters, got {len(p)}")
    return dict(zip(PARAM_NAMES, p))


def rz(phi):
    """Rotation about z by phi (3x3)."""
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


ROT = np.stack([rz(f) for f in PHI])  # (3 arms, 3, 3)


def _in_arm_frames(v):
    """v (..., 3 arms, 3) given in arm frames -> base frame: Rz(phi_i) v_i."""
    return np.einsum("iab,...ib->...ia", ROT, v)


# ---------------------------------------------------------------- lumped masses
def lumped(p):
    """Codourey's lumped quantities (conventions, "Parameters"):
    m_nt, m_b, r_Gb, I_b."""
    v = unpack(p)
    r, la = v["r_forearm"], v["l_a"]
    m_nt = v["m_plate"] + v["m_payload"] + 3.0 * (1.0 - r) * v["m_forearm"]
    m_b = v["m_arm"] + v["m_elbow"] + r * v["m_forearm"]
    r_gb = la * (v["m_arm"] / 2.0 + v["m_elbow"] + r * v["m_forearm"]) / m_b
    i_b = v["i_motor"] + la ** 2 * (v["m_arm"] / 3.0 + v["m_elbow"] + r * v["m_forearm"])
    return m_nt, m_b, r_gb, i_b


# ---------------------------------------------------------------- geometry
def elbows(p, q):
    """C_i = Rz(phi_i) [r_a + l_a cos q_i, 0, -l_a sin q_i]; shape (..., 3 arms, 3)."""
    v = unpack(p)
    q = np.asarray(q, dtype=float)
    local = np.stack([v["r_a"] + v["l_a"] * np.cos(q), np.zeros_like(q),
                      -v["l_a"] * np.sin(q)], axis=-1)
    return _in_arm_frames(local)


def plate_joints(p, x):
    """B_i = X + Rz(phi_i) [r_b, 0, 0]; shape (..., 3 arms, 3)."""
    v = unpack(p)
    x = np.asarray(x, dtype=float)
    off = np.stack([v["r_b"] * _C, v["r_b"] * _S, np.zeros(3)], axis=-1)
    return x[..., None, :] + off


def s_vectors(p, q, x):
    """s_i = B_i - C_i (rows), shape (..., 3 arms, 3)."""
    return plate_joints(p, x) - elbows(p, q)


def b_vectors(p, q):
    """b_i = d s_i / d q_i = Rz(phi_i) [l_a sin q_i, 0, l_a cos q_i]; (..., 3 arms, 3)."""
    v = unpack(p)
    q = np.asarray(q, dtype=float)
    local = np.stack([v["l_a"] * np.sin(q), np.zeros_like(q), v["l_a"] * np.cos(q)], axis=-1)
    return _in_arm_frames(local)


def closure_residual(p, q, x):
    """max_i |‖B_i - C_i‖² - l_b²| / l_b²  (the BAD_INPUT test of the contract)."""
    lb = unpack(p)["l_b"]
    s = s_vectors(p, q, x)
    return np.max(np.abs(np.sum(s * s, axis=-1) - lb ** 2), axis=-1) / lb ** 2


def sing_type2(p, q, x):
    """Parallel (type-2) measure |det[s1 s2 s3]| / l_b³."""
    lb = unpack(p)["l_b"]
    with np.errstate(invalid="ignore"):
        return np.abs(np.linalg.det(s_vectors(p, q, x))) / lb ** 3


def sing_type1(p, q, x):
    """Serial (type-1) measure min_i |s_i·b_i| / (l_a l_b)."""
    v = unpack(p)
    sb = np.sum(s_vectors(p, q, x) * b_vectors(p, q), axis=-1)
    return np.min(np.abs(sb), axis=-1) / (v["l_a"] * v["l_b"])


# ---------------------------------------------------------------- kinematics
def fk_newton(p, q, iterations=60, tol=1e-13):
    """Forward kinematics by Newton iteration on F_i(X) = ‖X - P_i‖² - l_b² = 0,
    P_i = C_i - Rz(phi_i)[r_b,0,0] (the sphere centres of the reduced plate).

    Start: the centroid of the P_i lowered by l_b, i.e. below the elbows, so
    that Newton lands on the lower of the two mirror solutions (working mode
    "plate below the elbows"); the result is rejected (NaN) unless it is
    converged (relative residual < tol) and lies below the plane of the P_i.
    """
    v = unpack(p)
    lb, rb = v["l_b"], v["r_b"]
    q = np.asarray(q, dtype=float)
    off = np.stack([rb * _C, rb * _S, np.zeros(3)], axis=-1)
    centres = elbows(p, q) - off                        # (..., 3, 3)
    x = centres.mean(axis=-2) - np.array([0.0, 0.0, lb])
    with np.errstate(all="ignore"):
        for _ in range(iterations):
            d = x[..., None, :] - centres               # (..., 3, 3)
            f = np.sum(d * d, axis=-1) - lb ** 2        # (..., 3)
            jac = 2.0 * d
            ok = np.isfinite(np.linalg.cond(jac)) & (np.abs(np.linalg.det(jac)) > 1e-300)
            jac_safe = np.where(ok[..., None, None], jac, np.eye(3))
            step = np.linalg.solve(jac_safe, f[..., None])[..., 0]
            x = x - np.where(ok[..., None], step, np.nan)
        d = x[..., None, :] - centres
        res = np.max(np.abs(np.sum(d * d, axis=-1) - lb ** 2), axis=-1) / lb ** 2
        normal = np.cross(centres[..., 1, :] - centres[..., 0, :],
                          centres[..., 2, :] - centres[..., 0, :])
        normal = normal * np.sign(normal[..., 2:3])     # upward normal of the centre plane
        below = np.sum((x - centres[..., 0, :]) * normal, axis=-1) < 0.0
        good = (res < tol) & below
    return np.where(good[..., None], x, np.nan)


#: Which root of the thesis's (1.11) is "elbows out" in our convention
#: (found and asserted in test_thesis.py): tan(theta/2) = (-A + sign*R)/(C - B).
THESIS_ELBOWS_OUT_SIGN = -1.0


def thesis_abc(p, x_th, beta):
    """A_i, B_i, C_i of the thesis (1.10)-(1.11) in *its* frame.

    x_th (..., 3) is the plate centre in the thesis frame, beta (3,) its beta_i.
    Mapping (see test_thesis.py): L = r_a, l = r_b, b = l_a, a = l_b, dL = L - l.
    """
    v = unpack(p)
    b, a, dl = v["l_a"], v["l_b"], v["r_a"] - v["r_b"]
    X, Y, Z = (np.asarray(x_th, dtype=float)[..., k, None] for k in range(3))
    cb, sb = np.cos(beta), np.sin(beta)
    A = 2.0 * b * Z * np.ones_like(cb)
    B = 2.0 * b * (X * cb + Y * sb - dl)
    C = -((X - dl * cb) ** 2 + (Y - dl * sb) ** 2 + Z ** 2 + b ** 2 - a ** 2)
    return A, B, C


def ik_thesis(p, x, sign=THESIS_ELBOWS_OUT_SIGN, beta0=0.0):
    """Inverse kinematics by the thesis's (1.11), mapped back: q_i = -theta_i.

    x is in *our* frame; the thesis frame is ours rotated by beta0 about z
    (X_th = Rz(beta0) X, beta_i = phi_i + beta0).  NaN where B²+A²-C² < 0.
    """
    x = np.asarray(x, dtype=float)
    x_th = np.einsum("ab,...b->...a", rz(beta0), x)
    A, B, C = thesis_abc(p, x_th, PHI + beta0)
    with np.errstate(all="ignore"):
        rad = B ** 2 + A ** 2 - C ** 2
        R = np.where(rad >= 0.0, np.sqrt(np.maximum(rad, 0.0)), np.nan)
        theta = 2.0 * np.arctan((-A + sign * R) / (C - B))
    q = -theta
    return np.angle(np.exp(1j * q))  # wrap to (-pi, pi]


def ik_closed_form(p, x):
    """The conventions' own elbows-out formula, q = atan2(A, B) + acos(-C/√(A²+B²))."""
    v = unpack(p)
    la, lb, R = v["l_a"], v["l_b"], v["r_a"] - v["r_b"]
    x = np.asarray(x, dtype=float)
    xi = np.einsum("iba,...b->...ia", ROT, x)   # Rz(-phi_i) X, (..., 3 arms, 3)
    xr, yi, zi = xi[..., 0] - R, xi[..., 1], xi[..., 2]
    A = 2.0 * la * zi
    B = -2.0 * la * xr
    C = xr ** 2 + yi ** 2 + zi ** 2 + la ** 2 - lb ** 2
    with np.errstate(all="ignore"):
        q = np.arctan2(A, B) + np.arccos(-C / np.hypot(A, B))
    return np.angle(np.exp(1j * q))


# ---------------------------------------------------------------- differences
def central_diff(f, x0, direction, h, order=1):
    """d^order/dt^order f(x0 + t direction) at t = 0, central differences with one
    Richardson step (steps h and 2h), truncation O(h⁴).  x0 (..., n), direction
    broadcastable to x0; f maps (..., n) -> (..., m...)."""
    x0 = np.asarray(x0, dtype=float)
    d = np.asarray(direction, dtype=float)

    def est(hh):
        if order == 1:
            return (f(x0 + hh * d) - f(x0 - hh * d)) / (2.0 * hh)
        if order == 2:
            return (f(x0 + hh * d) - 2.0 * f(x0) + f(x0 - hh * d)) / hh ** 2
        raise ValueError(order)

    return (4.0 * est(h) - est(2.0 * h)) / 3.0


def ik_fd_step(p, q, x):
    """Per-state step h (m, shape (n, 1)) for differences of ik, and the growth
    factor of the achievable FD accuracy, both from the type-1 measure μ₁.

    Near a serial singularity q_i ≈ acos(c) with 1 - c ≈ μ₁²/2: the workspace
    boundary is only d ≈ l_a μ₁²/2 away, ∂q/∂x ~ 1/(l_a μ₁), and ik itself is
    noisy by ε/μ₁ (acos).  With u = h/l_a the relative FD error is then
    ~ ε/u (rounding) + 16 u⁴/μ₁⁸ (truncation of the Richardson step), minimal
    for u ≈ 4e-4 μ₁^1.6, where both are ~5e-13 μ₁^-1.6: 5e-13 at μ₁ = 1,
    1e-9 at 1e-2, 3.5e-8 at 1e-3 (measured: 5e-9 at μ₁ = 1.5e-3).  The growth
    factor max(1, (1e-2/μ₁)^1.6) scales a tolerance set for μ₁ ≥ 1e-2."""
    mu1 = np.minimum(sing_type1(p, q, x), 1.0)
    h = 4e-4 * unpack(p)["l_a"] * mu1 ** 1.6
    return h[..., None], np.maximum(1.0, (1e-2 / mu1) ** 1.6)


def jacobian_fd(f, x0, h):
    """J[..., :, k] = d f / d x0_k by ``central_diff``; f: (..., 3) -> (..., 3)."""
    x0 = np.asarray(x0, dtype=float)
    cols = [central_diff(f, x0, np.eye(3)[k], h) for k in range(3)]
    return np.stack(cols, axis=-1)


def quadratic_form_matrix(energy, batch_shape, n):
    """A (batch_shape + (n, n)) of an energy exactly quadratic in its velocity,
    T(u) = ½ uᵀ A u, by polarisation: A_ij = (T(e_i + e_j) - T(e_i - e_j)) / 2.
    ``energy(u)`` takes velocities of shape batch_shape + (n,).  Exact up to
    rounding, since T has no higher-order terms to truncate."""
    e = np.eye(n)
    a = np.empty(tuple(batch_shape) + (n, n))
    for i in range(n):
        for j in range(n):
            plus, minus = (energy(np.broadcast_to(u, tuple(batch_shape) + (n,)))
                           for u in (e[i] + e[j], e[i] - e[j]))
            a[..., i, j] = (plus - minus) / 2.0
    return a


# ---------------------------------------------------------------- energies
def kinetic_energy(p, qd, jac):
    """T = ½ I_b |qd|² + ½ m_nt |J qd|² (Codourey §4.4, eq. 29-33)."""
    m_nt, _, _, i_b = lumped(p)
    qd = np.asarray(qd, dtype=float)
    xd = np.einsum("...ij,...j->...i", jac, qd)
    return 0.5 * i_b * np.sum(qd * qd, axis=-1) + 0.5 * m_nt * np.sum(xd * xd, axis=-1)


def potential_energy(p, q, z):
    """V = m_nt g z - m_b r_Gb g Σ sin q_i (arm centres of mass at -r_Gb sin q_i)."""
    v = unpack(p)
    m_nt, m_b, r_gb, _ = lumped(p)
    q = np.asarray(q, dtype=float)
    return m_nt * v["g"] * np.asarray(z) - m_b * r_gb * v["g"] * np.sum(np.sin(q), axis=-1)


# ---------------------------------------------------------------- contract table
#: The kernels of the public contract (docs/model.md): name -> (number of
#: state arguments after p, shape of the output for one state).
KERNELS = {
    "ik": (1, (3,)),
    "fk": (1, (3,)),
    "jacobian": (2, (3, 3)),
    "jacobian_inverse": (2, (3, 3)),
    "jdot_qdot": (3, (3,)),
    "mass_matrix": (2, (3, 3)),
    "coriolis": (3, (3,)),
    "coriolis_matrix": (3, (3, 3)),
    "gravity": (2, (3,)),
    "inverse_dynamics": (3, (3,)),
    "forward_dynamics": (3, (3,)),
}

#: Kernels whose arguments are (q, x, ...): x must close the loops with q.
KERNELS_WITH_X = ("jacobian", "jacobian_inverse", "jdot_qdot", "mass_matrix",
                  "coriolis", "coriolis_matrix", "gravity")
#: Kernels that report SINGULAR at a type-2 (parallel) singularity.
TYPE2_KERNELS = ("jacobian", "jdot_qdot", "mass_matrix", "coriolis", "coriolis_matrix",
                 "gravity", "inverse_dynamics", "forward_dynamics")
