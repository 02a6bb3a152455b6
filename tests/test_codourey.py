"""Codourey (1996), sections 3 and 4.3, reproduced in our conventions (which are
Codourey's: z up, q_i positive downwards, {R_i} = {R} rotated by φ_i), and its
misprints found and corrected.

What is printed and what is right (each checked below)
------------------------------------------------------
* (7) prints s_i = X - R_i [R, 0, 0]ᵀ + [L_A cos q_i, 0, -L_A sin q_i]ᵀ.
  Two misprints: the arm vector is not rotated into {R} by R_i, and it is
  *added* although C_iB_i = O B_i - (O A_i + A_i C_i) subtracts it.  Right:
  s_i = X - R_i [R + L_A cos q_i, 0, -L_A sin q_i]ᵀ = B_i - C_i.  (For arm 1,
  R_1 = 1, so the missing rotation alone would go unnoticed there.)
  (10), (11) and (15) — ṡ_i = Ẋ + b_i q̇_i, b_i = R_i[L_A sin q_i, 0, L_A cos q_i]ᵀ,
  ḃ_i = R_i[L_A cos q_i, 0, -L_A sin q_i]ᵀ q̇_i — are right, for the right s_i.
* (13) prints J = -S diag(s_iᵀb_i) with S = [s_1ᵀ; s_2ᵀ; s_3ᵀ]: the inverse is
  missing.  (12) gives J = -S⁻¹ diag(s_iᵀb_i).
* (14) prints Ẍ = -S⁻¹(Ṡ J + K) q̇ + J q̈ with K = diag(s_iᵀb_i + s_iᵀb_i).
  Differentiating (12): Ṡ Ẋ + S Ẍ + K q̇ + diag(s_iᵀb_i) q̈ = 0 with
  K = diag(ṡ_iᵀb_i + s_iᵀḃ_i): the dots are missing in the printed K.  The
  signs of (14) as printed are right once K has its dots (checked: flipping
  either sign breaks it), so the "sign" misprints of (14) the conventions
  mention come down to that K; with the printed K, J̇q̇ is wrong.
* (24) Γ = I_b q̈ + m_nt JᵀẌ - JᵀG_n - Γ_Gb with G_n = m_nt[0, 0, -g]ᵀ and
  Γ_Gb = m_b r_Gb g [cos q_i] (24a), Ẍ = d²f(q)/dt² (28): equals the
  inverse dynamics kernel; (27a), (27b), (27c) equal mass_matrix, coriolis
  and gravity.

Margins: a printed form is "wrong" if off by more than 1e-3 relative on every
sampled state (and 0.1 on the worst); "right" means 1e-9 against the
kernels (closed forms on both sides) and 1e-7 against finite differences.
"""

import numpy as np

import reference as ref
from conftest import sample_states

N = 80
SEED = 53
WRONG_MIN, WRONG_MAX = 1e-3, 0.1


def rot(v):
    """R_i v_i for v (..., 3 arms, 3) given in the arm frames."""
    return np.einsum("iab,...ib->...ia", ref.ROT, v)


def arm_vector(p, q):
    v = ref.unpack(p)
    return np.stack([v["l_a"] * np.cos(q), np.zeros_like(q), -v["l_a"] * np.sin(q)], -1)


def shoulder(p, q):
    v = ref.unpack(p)
    local = np.stack([np.full_like(q, v["r_a"] - v["r_b"]), np.zeros_like(q), np.zeros_like(q)], -1)
    return rot(local)


def s_printed(p, q, x):
    """(7) as printed: X - R_i[R,0,0] + [L_A cos q, 0, -L_A sin q] (unrotated, +)."""
    return x[..., None, :] - shoulder(p, q) + arm_vector(p, q)


def s_unrotated_only(p, q, x):
    """(7) with the sign repaired but the rotation still missing."""
    return x[..., None, :] - shoulder(p, q) - arm_vector(p, q)


def s_plus_only(p, q, x):
    """(7) with the rotation repaired but the plus sign kept."""
    return x[..., None, :] - shoulder(p, q) + rot(arm_vector(p, q))


def s_right(p, q, x):
    """(7) corrected: X - R_i[R + L_A cos q, 0, -L_A sin q]."""
    return x[..., None, :] - shoulder(p, q) - rot(arm_vector(p, q))


def b_vec(p, q):
    """(11)."""
    v = ref.unpack(p)
    return rot(np.stack([v["l_a"] * np.sin(q), np.zeros_like(q), v["l_a"] * np.cos(q)], -1))


def bdot_vec(p, q, qd):
    """(15)."""
    v = ref.unpack(p)
    return rot(np.stack([v["l_a"] * np.cos(q), np.zeros_like(q),
                         -v["l_a"] * np.sin(q)], -1)) * qd[..., :, None]


def closure(p, s):
    lb = ref.unpack(p)["l_b"]
    return np.abs(np.sum(s * s, -1) - lb ** 2) / lb ** 2      # (..., 3 arms)


def rel(a, b, axes=(-1,)):
    return np.sqrt(np.sum((a - b) ** 2, axis=axes)) / np.sqrt(np.sum(b ** 2, axis=axes))


def assert_wrong(err, what):
    assert np.min(err) > WRONG_MIN and np.max(err) > WRONG_MAX, (
        f"{what} as printed should be wrong, but is off by only min {np.min(err):.2e}, "
        f"max {np.max(err):.2e}")


def assert_mostly_wrong(err, what):
    """For one arm at a time: a wrong s_i can have the length l_b by accident on
    a few states (its closure error changes sign across the workspace), so ask
    for > 1e-3 on 90% of the states and > 0.1 on the worst."""
    assert np.mean(err > WRONG_MIN) >= 0.9 and np.max(err) > WRONG_MAX, (
        f"{what} should be wrong, but only {100 * np.mean(err > WRONG_MIN):.0f}% of the "
        f"states are off by > {WRONG_MIN:.0e} (max {np.max(err):.2e})")


def assert_right(err, tol, what):
    assert np.max(err) < tol, f"{what}: error {np.max(err):.2e} > {tol:.0e}"


def states(model, p):
    return sample_states(model, p, N, SEED)


# ------------------------------------------------------------------ (7)
def test_eq7_printed_does_not_close_the_loops(model, robot):
    name, p = robot
    q, x, _, _ = states(model, p)
    assert_right(closure(p, s_right(p, q, x)), 1e-12, f"{name}: corrected (7)")
    np.testing.assert_allclose(s_right(p, q, x), ref.s_vectors(p, q, x), atol=1e-15)
    assert_wrong(np.max(closure(p, s_printed(p, q, x)), -1), f"{name}: (7)")
    # each misprint on its own: the sign breaks every arm ...
    plus = closure(p, s_plus_only(p, q, x))
    for arm in range(3):
        assert_mostly_wrong(plus[:, arm], f"{name}: (7) plus sign, arm {arm + 1}")
    # ... the missing rotation breaks arms 2 and 3 but not arm 1 (R_1 = 1)
    unrot = closure(p, s_unrotated_only(p, q, x))
    assert_right(unrot[:, 0], 1e-12, f"{name}: (7) unrotated, arm 1")
    for arm in (1, 2):
        assert_mostly_wrong(unrot[:, arm], f"{name}: (7) unrotated, arm {arm + 1}")


def test_eq10_11_15_are_derivatives_of_the_corrected_s(model, robot):
    """b_i = ∂s_i/∂q_i (11) and ḃ_i = d b_i/dt (15), by central differences of
    the corrected s_i; the printed s_i has another derivative."""
    name, p = robot
    q, x, qd, _ = states(model, p)
    h = 1e-4
    for k in range(3):
        e = np.eye(3)[k]
        for sfun, expect_right in ((s_right, True), (s_printed, False)):
            ds = (4 * (sfun(p, q + h * e, x) - sfun(p, q - h * e, x)) / (2 * h)
                  - (sfun(p, q + 2 * h * e, x) - sfun(p, q - 2 * h * e, x)) / (4 * h)) / 3
            err = rel(b_vec(p, q)[:, k], ds[:, k])
            if expect_right:
                assert_right(err, 1e-9, f"{name}: b_{k + 1} = ∂s/∂q")
            else:
                assert_wrong(err, f"{name}: ∂s/∂q of the printed (7) vs (11), arm {k + 1}")
    db = ref.central_diff(lambda t: b_vec(p, q + t[..., :1] * qd), np.zeros((N, 1)), 1.0, 1e-4)
    assert_right(rel(bdot_vec(p, q, qd), db, (-2, -1)), 1e-9, f"{name}: (15)")


# ------------------------------------------------------------------ (13)
def jac_right(p, q, x):
    s = s_right(p, q, x)
    sb = np.sum(s * b_vec(p, q), -1)
    return -np.linalg.solve(s, sb[..., :, None] * np.eye(3))


def test_eq13_needs_the_inverse(model, robot):
    name, p = robot
    q, x, _, _ = states(model, p)
    kernel = model.jacobian(p, q, x)
    s = s_right(p, q, x)
    sb = np.sum(s * b_vec(p, q), -1)
    printed = -s @ (sb[..., :, None] * np.eye(3))
    assert_wrong(rel(printed, kernel, (-2, -1)), f"{name}: (13)")
    assert_right(rel(jac_right(p, q, x), kernel, (-2, -1)), 1e-12, f"{name}: -S⁻¹ diag(sᵀb)")


# ------------------------------------------------------------------ (14)
def jdot_qdot_14(p, q, x, qd, k_form="right", sign_outer=-1.0, sign_k=1.0):
    """J̇q̇ from (14): sign_outer · S⁻¹(Ṡ J + sign_k · K) q̇."""
    s = s_right(p, q, x)
    b = b_vec(p, q)
    jac = jac_right(p, q, x)
    xd = np.einsum("...ij,...j->...i", jac, qd)
    sd = xd[..., None, :] + b * qd[..., :, None]                      # (10)
    if k_form == "right":
        kdiag = np.sum(sd * b, -1) + np.sum(s * bdot_vec(p, q, qd), -1)
    else:                                                            # printed: sᵀb + sᵀb
        kdiag = 2.0 * np.sum(s * b, -1)
    inner = np.einsum("...ij,...jk,...k->...i", sd, jac, qd) + sign_k * kdiag * qd
    return sign_outer * np.linalg.solve(s, inner[..., None])[..., 0]


def test_eq14(model, robot):
    name, p = robot
    q, x, qd, _ = states(model, p)
    kernel = model.jdot_qdot(p, q, x, qd)
    assert_right(rel(jdot_qdot_14(p, q, x, qd), kernel), 1e-12, f"{name}: (14) with K dotted")
    assert_wrong(rel(jdot_qdot_14(p, q, x, qd, k_form="printed"), kernel),
                 f"{name}: (14) with the printed K")
    assert_wrong(rel(jdot_qdot_14(p, q, x, qd, sign_outer=+1.0), kernel),
                 f"{name}: (14) with +S⁻¹ (its printed sign is right)")
    assert_wrong(rel(jdot_qdot_14(p, q, x, qd, sign_k=-1.0), kernel),
                 f"{name}: (14) with ṠJ - K (its printed sign is right)")


# ------------------------------------------------------------------ (24)-(28)
def xdd_fd(model, p, q, qd, qdd):
    """(28): Ẍ = d²/dt² f(q(t)), q(t) = q + q̇t + ½q̈t², central second
    differences with one Richardson step; the step keeps |Δq| ≈ 1e-3 rad."""
    speed = np.maximum(np.linalg.norm(qd, axis=-1), np.sqrt(np.linalg.norm(qdd, axis=-1)))
    h = 1e-3 / np.max(speed)

    def f(t):
        return model.fk(p, q + qd * t + 0.5 * qdd * t ** 2)

    def est(hh):
        return (f(hh) - 2 * f(0.0) + f(-hh)) / hh ** 2

    return (4 * est(h) - est(2 * h)) / 3


def test_eq24_with_xdd_from_fd_is_inverse_dynamics(model, robot):
    """Error budget: Ẍ by (28) is ~1e-9 relative (test_kinematics_fd.py), so
    Γ agrees with inverse_dynamics to 1e-7 of the sum of its term sizes."""
    name, p = robot
    q, x, qd, qdd = states(model, p)
    v = ref.unpack(p)
    m_nt, m_b, r_gb, i_b = ref.lumped(p)
    jac = model.jacobian(p, q, x)
    xdd = xdd_fd(model, p, q, qd, qdd)
    g_n = m_nt * np.array([0.0, 0.0, -v["g"]])
    gamma_gb = m_b * r_gb * v["g"] * np.cos(q)                          # (24a)
    terms = [i_b * qdd, m_nt * np.einsum("...ji,...j->...i", jac, xdd),
             -np.einsum("...ji,j->...i", jac, g_n), -gamma_gb]
    gamma = sum(terms)                                                  # (24)
    tau = model.inverse_dynamics(p, q, qd, qdd)
    scale = sum(np.linalg.norm(t, axis=-1) for t in terms)
    err = np.linalg.norm(gamma - tau, axis=-1) / scale
    assert_right(err, 1e-7, f"{name}: (24) vs inverse_dynamics")
    # with (24a)'s sign flipped the torques are wrong: the sign is right
    wrong = gamma + 2 * gamma_gb
    assert_wrong(np.linalg.norm(wrong - tau, axis=-1) / scale, f"{name}: (24) with -Γ_Gb flipped")


def test_eq27_terms(model, robot):
    """(27a) A = I_b + m_nt JᵀJ, (27b) m_nt Jᵀ J̇q̇, (27c) -Jᵀ m_nt[0,0,-g] - Γ_Gb,
    with J and J̇q̇ from the corrected (13), (14): equal the kernels to 1e-12
    (closed forms on both sides; measured ≤ 7e-15)."""
    name, p = robot
    q, x, qd, _ = states(model, p)
    v = ref.unpack(p)
    m_nt, m_b, r_gb, i_b = ref.lumped(p)
    jac = jac_right(p, q, x)
    a = i_b * np.eye(3) + m_nt * np.einsum("...ki,...kj->...ij", jac, jac)
    cc = m_nt * np.einsum("...ki,...k->...i", jac, jdot_qdot_14(p, q, x, qd))
    grav = (-np.einsum("...ki,k->...i", jac, m_nt * np.array([0, 0, -v["g"]]))
            - m_b * r_gb * v["g"] * np.cos(q))
    assert_right(rel(a, model.mass_matrix(p, q, x), (-2, -1)), 1e-12, f"{name}: (27a)")
    assert_right(rel(cc, model.coriolis(p, q, x, qd)), 1e-12, f"{name}: (27b)")
    assert_right(rel(grav, model.gravity(p, q, x)), 1e-12, f"{name}: (27c)")
