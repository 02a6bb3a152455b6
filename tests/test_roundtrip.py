"""Position kinematics of the NumPy kernels: ik ∘ fk = id, fk ∘ ik = id, the
working modes of the conventions, and agreement with the independent
reference (Newton FK, thesis tan(θ/2) IK, the conventions' closed-form IK).

Tolerances, all from rounding (ε = 2.2e-16) amplified by the conditioning at
the singularity margin μ ≥ 1e-3 of the sampled states:
* angles: fk's rounding ε|x| mapped by ‖J⁻¹‖ ~ 1/(l_a μ₁) and acos's
  ε / sin ψ ~ ε/μ₁ give ≤ 1e-12 rad; asserted 1e-10 rad.
* positions: ik's rounding mapped by ‖J‖ ~ l_a/μ₂ gives ≤ 1e-12 l_b;
  asserted 1e-10 l_b.
* against the Newton reference (converged to a residual < 1e-13, mapped by
  1/μ₂ ≤ 1e3): asserted 1e-9 l_b.
"""

import numpy as np
import pytest

import reference as ref
from conftest import ROBOT_BY_NAME, sample_states

N = 300
SEED = 5
TOL_Q = 1e-10


def wrap(a):
    return np.angle(np.exp(1j * np.asarray(a)))


def test_ik_of_fk_is_identity(model, robot):
    name, p = robot
    q, x, _, _ = sample_states(model, p, N, SEED)
    err = np.max(np.abs(wrap(model.ik(p, x) - q)))
    assert err < TOL_Q, f"{name}: max |ik(fk(q)) - q| = {err:.3e} rad"


def test_fk_of_ik_is_identity(model, robot):
    name, p = robot
    _, x, _, _ = sample_states(model, p, N, SEED)
    q2 = model.ik(p, x)
    err = np.max(np.abs(model.fk(p, q2) - x))
    lb = ref.unpack(p)["l_b"]
    assert err < 1e-10 * lb, f"{name}: max |fk(ik(x)) - x| = {err:.3e} m"


def test_fk_matches_reference_newton(model, robot):
    """The states are drawn with the reference Newton FK (not the emitted one, which
    would hide every state where it wrongly fails): the emitted fk must succeed on
    all of them and agree to 1e-9 l_b."""
    name, p = robot
    q, x_ref, _, _ = sample_states(None, p, N, SEED)
    x, status = model.fk_with_status(p, q)
    bad = np.flatnonzero(status != model.OK)
    assert bad.size == 0, f"{name}: fk fails on {bad.size} reference states, e.g. q = {q[bad[0]]}"
    err = np.max(np.abs(x - x_ref))
    lb = ref.unpack(p)["l_b"]
    assert err < 1e-9 * lb, f"{name}: max |fk - Newton fk| = {err:.3e} m"


def test_fk_closes_the_loops_below_the_elbows(model, robot):
    """fk(q) satisfies the three closure equations and is the lower of the two
    intersection points: its mirror image through the plane of the sphere
    centres (the other solution) has a larger z."""
    name, p = robot
    q, x, _, _ = sample_states(model, p, N, SEED)
    assert np.max(ref.closure_residual(p, q, x)) < 1e-12, name
    v = ref.unpack(p)
    off = np.stack([v["r_b"] * np.cos(ref.PHI), v["r_b"] * np.sin(ref.PHI), np.zeros(3)], -1)
    c = ref.elbows(p, q) - off
    n = np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0])
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    mirror = x - 2.0 * np.sum((x - c[:, 0]) * n, -1, keepdims=True) * n
    assert np.max(ref.closure_residual(p, q, mirror)) < 1e-9, "mirror is the other solution"
    assert np.all(x[:, 2] < mirror[:, 2]), f"{name}: fk returned the upper solution"


def test_ik_matches_both_reference_iks(model, robot):
    """Emitted ik = the conventions' atan2/acos closed form = the thesis's (1.11)
    with the elbows-out sign, on random points of the workspace."""
    name, p = robot
    _, x, _, _ = sample_states(model, p, N, SEED + 1)
    q = model.ik(p, x)
    assert np.max(np.abs(wrap(q - ref.ik_closed_form(p, x)))) < TOL_Q, name
    assert np.max(np.abs(wrap(q - ref.ik_thesis(p, x)))) < TOL_Q, name


def test_ik_is_elbows_out(model, robot):
    """Conventions: P_u E_w - P_w E_u > 0 on every arm (equal to -s_i·b_i)."""
    name, p = robot
    _, x, _, _ = sample_states(model, p, N, SEED + 2)
    q = model.ik(p, x)
    v = ref.unpack(p)
    xi = np.einsum("iba,...b->...ia", ref.ROT, x)          # plate in arm frames
    pu, pw = xi[..., 0] - (v["r_a"] - v["r_b"]), xi[..., 2]
    eu, ew = v["l_a"] * np.cos(q), -v["l_a"] * np.sin(q)
    side = pu * ew - pw * eu
    assert np.all(side > 0.0), f"{name}: elbows in at {np.argwhere(side <= 0.0)[:3]}"


@pytest.mark.parametrize("shape", [(), (7,), (2, 3, 4)])
def test_position_kernels_broadcast(model, shape):
    """(..., 3) in, (..., 3) out, and each element equals the one-state call
    (every other kernel: test_c_vs_numpy.py)."""
    p = ROBOT_BY_NAME["autonox_rl5"]
    q_all, x_all, _, _ = sample_states(model, p, 24, SEED + 3)
    k = int(np.prod(shape))
    q = q_all[:k].reshape(shape + (3,))
    x = x_all[:k].reshape(shape + (3,))
    for fn, arg in ((model.fk, q), (model.ik, x)):
        out = fn(p, arg)
        assert out.shape == shape + (3,)
        flat = out.reshape(-1, 3)
        for j in range(k):
            # batched and one-state paths may round differently in the last bit
            np.testing.assert_allclose(flat[j], fn(p, arg.reshape(-1, 3)[j]),
                                       rtol=1e-13, atol=1e-15)
