"""Rodríguez García (2012, in Spanish), sections 1.3 and 2.1, reproduced through
an explicit mapping onto our conventions, misprints found and corrected.

Mapping (thesis -> ours)
------------------------
* lengths: L = r_a (base radius), l = r_b (plate radius), b = l_a (arm),
  a = l_b (forearm, "paralelogramo"), ΔL = L - l = r_a - r_b;
* frame: Z up in both.  The thesis frame is ours rotated about z by a
  constant β0: X_th = Rz(β0) X, and arm i points along β_i = φ_i + β0
  (φ_i = 0°, 120°, 240°).  The thesis's figures (1.6-1.9) use e_1 at -30°,
  e_2 at 210°, e_3 at 90°, i.e. β0 = -30° with arms 2 and 3 numbered the other
  way round; sections 1.3 and 2.1 are written for any β_i, so we test several
  β0 (the numbering does not matter there: every formula is per arm);
* arm angle: θ_i = -q_i.  The thesis's elbow is
  X_ci = (L + b cos θ_i)(cos β_i, sin β_i), Z_ci = b sin θ_i, ours is
  C_i = Rz(φ_i)[r_a + l_a cos q_i, 0, -l_a sin q_i]: same point with θ = -q
  (θ is measured upwards, q downwards);
* hence J_θ(x) = ∂θ/∂X_th = -J⁻¹ Rz(β0)ᵀ, J⁻¹ = ∂q/∂X our jacobian_inverse.

What the thesis prints and what is right (each checked below)
-------------------------------------------------------------
* (1.9), (1.10) and the A_i, B_i, C_i of (1.11) are right;
* (1.11) tan(θ_i/2) = (-A_i ± √(B_i² + A_i² - C_i²)) / (C_i - B_i) is right;
  the *minus* root is elbows out in our convention (the plus root is the
  elbows-in assembly of the same arm);
* (2.1) and (2.2) are right, but their product (2.3) is misprinted twice:
  printed  [-2D_i(-A_i^j ∓ R_i^j) + 2h_i^∓ D_i^j] / (D_i² + (h_i^±)²),
  right    [ 2D_i(-A_i^j ± R_i^j) - 2h_i^± D_i^j] / (D_i² + (h_i^±)²):
  (i) the overall sign of the numerator is flipped, (ii) the numerator uses
  the other root (∓, h^∓) than the denominator and the IK (±, h^±);
* A_i^j, B_i^j, C_i^1, C_i^2 and R_i^1 are right; misprinted are
  C_i^3 = Z (right: -2Z, since C_i contains -Z²),
  D_i^1, D_i^2 = 2[-X + (ΔL + b) cos β_i], ... (right: ΔL - b, since
  D_i = C_i - B_i and B_i^1 = +2b cos β_i),
  D_i^3 = Z (right: -2Z = C_i^3 - B_i^3),
  R_i^2 = (B_i B_i^2 - C_i C_i^3)/R_i (right: C_i C_i^2),
  R_i^3 = (2bA_i - 2Z C_i)/R_i (right: (2bA_i + 2Z C_i)/R_i = (A_i A_i^3 -
  C_i C_i^3)/R_i with C_i^3 = -2Z).

Margins: a "wrong" formula must be off by more than 1e-3 (relative, on every
sampled state, and by more than 0.1 on the worst one); a "right" one must
agree to 1e-7 with central differences (one Richardson step, per-state step
and tolerance growth near serial singularities from reference.ik_fd_step:
~1e-12 .. 1e-9 expected) and to 1e-9 with the kernels.  Both sides are closed
forms, but (2.3) is evaluated from x alone through the half-angle quantities
h = -A ± R and D = C - B, which cancel where they are small against A and R: the
error follows eps (|A| + |R|) / sqrt(D^2 + h^2) (the ratio stays below 1e-13) and
reaches 4e-10 on random1 in well-conditioned states (cond J ~ 2), where the kernel
agrees with a 40-digit evaluation of -(dPhi/dq)^-1 dPhi/dX to 1e-16.
"""

import numpy as np
import pytest

import reference as ref
from conftest import ROBOTS, sample_states

BETA0 = [0.0, -np.pi / 6.0, 2.0]      # 0, the thesis's own -30°, and an arbitrary one
N = 60
SEED = 41
WRONG_MIN = 1e-3
WRONG_MAX = 0.1
RIGHT_FD = 1e-7
RIGHT_KERNEL = 1e-9


def to_thesis(x, beta0):
    return np.einsum("ab,...b->...a", ref.rz(beta0), x)


def rel(a, b, axes):
    return np.sqrt(np.sum((a - b) ** 2, axis=axes)) / np.sqrt(np.sum(b ** 2, axis=axes))


def assert_wrong(err, what):
    assert np.min(err) > WRONG_MIN and np.max(err) > WRONG_MAX, (
        f"{what} as printed should be wrong, but its relative error is only "
        f"min {np.min(err):.2e} / max {np.max(err):.2e}")


def assert_right(err, tol, what):
    assert np.max(err) < tol, f"{what}: relative error {np.max(err):.2e} > {tol:.0e}"


# ------------------------------------------------------------------ (1.9)-(1.11)
@pytest.mark.parametrize("beta0", BETA0)
def test_1_9_is_our_closure(model, robot, beta0):
    """(1.9) and (1.10) at arbitrary (q, x), not only closing ones: with θ = -q,
    (1.9)'s right side minus a² equals ‖B_i - C_i‖² - l_b², and (1.10)'s left
    side, A sin θ + B cos θ + C, is its negative."""
    name, p = robot
    v = ref.unpack(p)
    b, a, dl = v["l_a"], v["l_b"], v["r_a"] - v["r_b"]
    rng = np.random.default_rng(7)
    q = rng.uniform(-1, 1.5, (N, 3))
    x = rng.uniform(-0.5, 0.5, (N, 3)) * v["l_b"] - [0, 0, v["l_b"]]
    xt = to_thesis(x, beta0)
    beta = ref.PHI + beta0
    X, Y, Z = xt[:, 0:1], xt[:, 1:2], xt[:, 2:3]
    th = -q
    rhs_1_9 = ((X - dl * np.cos(beta) - b * np.cos(th) * np.cos(beta)) ** 2
               + (Y - dl * np.sin(beta) - b * np.cos(th) * np.sin(beta)) ** 2
               + (Z - b * np.sin(th)) ** 2)
    s = ref.s_vectors(p, q, x)
    ours = np.sum(s * s, -1) - a ** 2
    np.testing.assert_allclose(rhs_1_9 - a ** 2, ours, rtol=1e-12, atol=1e-14 * a ** 2)
    A, B, C = ref.thesis_abc(p, xt, beta)
    np.testing.assert_allclose(A * np.sin(th) + B * np.cos(th) + C, -ours,
                               rtol=1e-12, atol=1e-13 * a ** 2)


def thesis_ik(p, x, beta0, sign):
    """θ from (1.11) as printed, in the thesis frame; returns q = -θ."""
    A, B, C = ref.thesis_abc(p, to_thesis(x, beta0), ref.PHI + beta0)
    with np.errstate(all="ignore"):
        t = (-A + sign * np.sqrt(B ** 2 + A ** 2 - C ** 2)) / (C - B)
    return -2.0 * np.arctan(t)


@pytest.mark.parametrize("beta0", BETA0)
def test_1_11_minus_root_is_our_elbows_out_ik(model, robot, beta0):
    name, p = robot
    _, x, _, _ = sample_states(model, p, N, SEED)
    q = model.ik(p, x)
    minus = thesis_ik(p, x, beta0, -1.0)
    plus = thesis_ik(p, x, beta0, +1.0)
    d_minus = np.abs(np.angle(np.exp(1j * (minus - q))))
    d_plus = np.abs(np.angle(np.exp(1j * (plus - q))))
    assert np.max(d_minus) < 1e-10, f"{name}: (1.11) minus root vs ik: {np.max(d_minus):.2e} rad"
    assert np.min(d_plus) > 1e-2, f"{name}: the plus root is not a different assembly"
    assert ref.THESIS_ELBOWS_OUT_SIGN == -1.0
    # the plus root is the other assembly of the same arms: it closes the loops
    # too, with the elbows in (s_i·b_i > 0, conventions' "elbows out" test fails)
    s = ref.s_vectors(p, plus, x)
    assert np.max(np.abs(np.sum(s * s, -1) / ref.unpack(p)["l_b"] ** 2 - 1)) < 1e-9
    assert np.all(np.sum(s * ref.b_vectors(p, plus), -1) > 0)


# ------------------------------------------------------------------ (2.1)-(2.3)
def partials(p, xt, beta, fix=frozenset(("C3", "D12", "D3", "R2", "R3"))):
    """F_i^j = ∂F_i/∂X_j of section 2.1, as printed except for the misprints
    named in `fix`, which are replaced by their right forms.  Corrected D and R
    partials are derived from the current C^j (D = C - B, R² = B² + A² - C²),
    so a printed C^3 propagates into them."""
    v = ref.unpack(p)
    b, dl = v["l_a"], v["r_a"] - v["r_b"]
    X, Y, Z = xt[..., 0:1], xt[..., 1:2], xt[..., 2:3]
    cb, sb = np.cos(beta), np.sin(beta)
    A, B, C = ref.thesis_abc(p, xt, beta)
    R = np.sqrt(B ** 2 + A ** 2 - C ** 2)
    one = np.ones_like(A)
    dA = [0 * one, 0 * one, 2 * b * one]
    dB = [2 * b * cb * one, 2 * b * sb * one, 0 * one]
    dC = [2 * (-X + dl * cb), 2 * (-Y + dl * sb), (-2 * Z if "C3" in fix else Z) * one]
    if "D12" in fix:
        d12 = [dC[0] - dB[0], dC[1] - dB[1]]
    else:
        d12 = [2 * (-X + (dl + b) * cb), 2 * (-Y + (dl + b) * sb)]
    d3 = (dC[2] - dB[2]) if "D3" in fix else Z * one
    dD = d12 + [d3]
    r1 = (B * dB[0] - C * dC[0]) / R
    r2 = (B * dB[1] - C * (dC[1] if "R2" in fix else dC[2])) / R
    r3 = ((A * dA[2] - C * dC[2]) / R) if "R3" in fix else (2 * b * A - 2 * Z * C) / R
    return {"A": dA, "B": dB, "C": dC, "D": dD, "R": [r1, r2, r3]}, (A, B, C, R)


def j_theta(p, x, beta0, sign=-1.0, fix=frozenset(("C3", "D12", "D3", "R2", "R3")),
            assembly="right"):
    """J_θ(x) of (2.3), rows i (arms), columns j (X, Y, Z of the thesis frame)."""
    xt = to_thesis(x, beta0)
    d, (A, B, C, R) = partials(p, xt, ref.PHI + beta0, fix)
    D = C - B
    h = -A + sign * R
    h_other = -A - sign * R
    den = D ** 2 + h ** 2
    cols = []
    for j in range(3):
        aj, rj, dj = d["A"][j], d["R"][j], d["D"][j]
        if assembly == "printed":     # -2D(-A^j ∓ R^j) + 2h^∓ D^j
            num = -2 * D * (-aj - sign * rj) + 2 * h_other * dj
        elif assembly == "sign only":     # the sign repaired, the ∓ kept
            num = 2 * D * (-aj - sign * rj) - 2 * h_other * dj
        elif assembly == "root only":     # the ∓ repaired, the sign kept
            num = -2 * D * (-aj + sign * rj) + 2 * h * dj
        elif assembly == "chain":     # (2.1) × (2.2) as printed
            num = (2 * D ** 2 / den) * (D * (-aj + sign * rj) - h * dj) / D ** 2 * den
        else:                         # right: 2D(-A^j ± R^j) - 2h^± D^j
            num = 2 * D * (-aj + sign * rj) - 2 * h * dj
        cols.append(num / den)
    return np.stack(cols, axis=-1)


def kernel_j_theta(model, p, q, x, beta0):
    return -np.einsum("...ik,jk->...ij", model.jacobian_inverse(p, q, x), ref.rz(beta0))


def fd_j_theta(model, p, q, x, beta0):
    """∂θ/∂X_th by central differences of -ik(Rz(β0)ᵀ X_th), with the per-state
    step of reference.ik_fd_step; returns it and its tolerance growth factor."""
    rt = ref.rz(beta0).T
    xt = to_thesis(x, beta0)
    h, growth = ref.ik_fd_step(p, q, x)
    fd = ref.jacobian_fd(lambda y: -model.ik(p, np.einsum("ab,...b->...a", rt, y)), xt, h)
    return fd, growth


def states(model, p):
    q, x, _, _ = sample_states(model, p, N, SEED)
    return q, x


@pytest.mark.parametrize("beta0", BETA0)
def test_2_3_corrected_matches_jacobian_inverse(model, robot, beta0):
    name, p = robot
    q, x = states(model, p)
    right = j_theta(p, x, beta0)
    assert_right(rel(right, kernel_j_theta(model, p, q, x, beta0), (-2, -1)), RIGHT_KERNEL,
                 f"{name}: corrected (2.3) vs jacobian_inverse")
    fd, growth = fd_j_theta(model, p, q, x, beta0)
    assert_right(rel(right, fd, (-2, -1)) / growth, RIGHT_FD, f"{name}: corrected (2.3) vs FD of ik")
    # (2.1) × (2.2) as printed is the corrected (2.3): only (2.3) itself is misprinted
    chain = j_theta(p, x, beta0, assembly="chain")
    assert_right(rel(chain, right, (-2, -1)), 1e-12, f"{name}: (2.1)·(2.2)")


@pytest.mark.parametrize("beta0", BETA0)
def test_2_3_as_printed_does_not_match(model, robot, beta0):
    name, p = robot
    q, x = states(model, p)
    fd, _ = fd_j_theta(model, p, q, x, beta0)
    printed = j_theta(p, x, beta0, fix=frozenset(), assembly="printed")
    assert_wrong(rel(printed, fd, (-2, -1)), f"{name}: (2.3) with every partial")


@pytest.mark.parametrize("assembly", ["printed", "sign only", "root only"])
def test_2_3_assembly_misprints(model, assembly):
    """With every partial right, the printed assembly, and each half-repaired
    one, is still wrong: both the sign and the ∓ are misprints."""
    for name, p in ROBOTS:
        for beta0 in BETA0:
            q, x = states(model, p)
            got = j_theta(p, x, beta0, assembly=assembly)
            assert_wrong(rel(got, kernel_j_theta(model, p, q, x, beta0), (-2, -1)),
                         f"{name} β0={beta0:.2f}: (2.3) assembly '{assembly}'")


MISPRINTS = ["C3", "D12", "D3", "R2", "R3"]


@pytest.mark.parametrize("misprint", MISPRINTS)
def test_each_partial_misprint_breaks_the_jacobian(model, misprint):
    """Everything right except one printed partial (and what follows from it):
    (2.3) no longer matches jacobian_inverse."""
    for name, p in ROBOTS:
        for beta0 in BETA0:
            q, x = states(model, p)
            got = j_theta(p, x, beta0, fix=frozenset(MISPRINTS) - {misprint})
            assert_wrong(rel(got, kernel_j_theta(model, p, q, x, beta0), (-2, -1)),
                         f"{name} β0={beta0:.2f}: printed {misprint}")


@pytest.mark.parametrize("beta0", BETA0)
def test_each_partial_against_finite_differences(model, robot, beta0):
    """Every F_i^j against central differences of F_i: printed right ones and the
    corrected misprints agree; each misprinted one is wrong by a margin."""
    name, p = robot
    q, x = states(model, p)
    xt = to_thesis(x, beta0)
    beta = ref.PHI + beta0
    h, growth = ref.ik_fd_step(p, q, x)     # R ~ μ₁: the same ill-conditioning as ik

    def funcs(y):
        A, B, C = ref.thesis_abc(p, y, beta)
        return {"A": A, "B": B, "C": C, "D": C - B, "R": np.sqrt(B ** 2 + A ** 2 - C ** 2)}

    fd = {}
    for key in "ABCDR":
        cols = [ref.central_diff(lambda y: funcs(y)[key], xt, np.eye(3)[j], h) for j in range(3)]
        fd[key] = cols
    right, _ = partials(p, xt, beta)
    printed, _ = partials(p, xt, beta, fix=frozenset())
    wrong_where = {("C", 2): "C3", ("D", 0): "D12", ("D", 1): "D12", ("D", 2): "D3",
                   ("R", 1): "R2", ("R", 2): "R3"}
    for key in "ABCDR":
        for j in range(3):
            scale = np.max(np.abs(fd[key][j])) + np.max(np.abs(funcs(xt)[key])) / ref.unpack(p)["l_b"]
            err_right = np.abs(right[key][j] - fd[key][j]) / scale / growth[:, None]
            assert_right(err_right, RIGHT_FD, f"{name}: corrected {key}_i^{j + 1}")
            err_printed = np.abs(printed[key][j] - fd[key][j]) / scale
            if (key, j) in wrong_where:
                assert_wrong(np.max(err_printed, axis=-1), f"{name}: {key}_i^{j + 1}")
            else:
                assert_right(err_printed / growth[:, None], RIGHT_FD,
                             f"{name}: printed {key}_i^{j + 1}")
