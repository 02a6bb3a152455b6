"""Velocity and acceleration kinematics of the NumPy kernels against finite
differences of the emitted position kernels.

Codourey (1996, eq. 3-4) computes J by *forward* differences of the direct
geometric model, whose error is O(Δ) ≈ 1e-8 at best.  Here: *central*
differences with one Richardson step (steps h and 2h; reference.central_diff),
truncation O(h⁴).  With h = 1e-3 rad the truncation is ~ h⁴ |f⁽⁵⁾| / 30 ≈ 3e-14
|f⁽⁵⁾| and the rounding ~ ε |x| / h ≈ 1e-13 |x|, both far below the tolerances,
which leave a factor ≥ 1e3 for the growth of the derivatives near the
singularity margin of the sampled states (measures > 1e-3).

Every test takes the worst relative error over all canonical robots and the
sampled states and asserts it, naming the robot and the state.
"""

import numpy as np
import pytest

import reference as ref
from conftest import ROBOTS, sample_states

N = 200
SEED = 11
H_Q = 1e-3          # rad, step of the differences in joint space

#: Tolerance on first derivatives (J, J⁻¹): see the module docstring — the FD
#: error is ~1e-12 relative away from singularities; 1e-8 leaves 1e4 of room for
#: the amplification near the singularity margin, and a wrong term in J (a
#: sign, a missing factor) is an O(1) error.
TOL_FIRST = 1e-8
#: Tolerance on J̇q̇ (a second difference: rounding ~ 4 ε |x| / δ² with δ = 1e-3
#: rad, ~1e-9 relative to l_a |q̇|²).
TOL_SECOND = 1e-6


def rel_err(a, b, floor=0.0):
    """‖a - b‖ / max(‖b‖, floor) over the trailing axes (Frobenius)."""
    axes = tuple(range(1, np.ndim(b)))
    num = np.sqrt(np.sum((np.asarray(a) - b) ** 2, axis=axes))
    den = np.maximum(np.sqrt(np.sum(np.asarray(b) ** 2, axis=axes)), floor)
    return num / den


def worst(label, errors):
    """errors: list of (robot name, array over states) -> (value, where)."""
    best = (-1.0, None)
    for name, e in errors:
        k = int(np.argmax(e))
        if not np.isfinite(e).all():
            return np.inf, f"{name}: non-finite error at state {int(np.argmin(np.isfinite(e)))}"
        if e[k] > best[0]:
            best = (float(e[k]), f"{name} state {k}")
    return best


def fd_jacobian_of_fk(model, p, q):
    return ref.jacobian_fd(lambda qq: model.fk(p, qq), q, H_Q)


def test_jacobian_vs_fd_of_fk(model):
    errors = []
    for name, p in ROBOTS:
        q, x, _, _ = sample_states(model, p, N, SEED)
        errors.append((name, rel_err(model.jacobian(p, q, x), fd_jacobian_of_fk(model, p, q))))
    value, where = worst("J", errors)
    print(f"worst relative error of J vs FD(fk): {value:.2e} ({where})")
    assert value < TOL_FIRST, f"J vs FD of fk: worst relative error {value:.3e} at {where}"


def test_jacobian_inverse_vs_fd_of_ik(model):
    """Step and tolerance per state from the type-1 measure: reference.ik_fd_step."""
    errors = []
    for name, p in ROBOTS:
        q, x, _, _ = sample_states(model, p, N, SEED)
        h, growth = ref.ik_fd_step(p, q, x)
        tol = TOL_FIRST * growth
        fd = ref.jacobian_fd(lambda xx: model.ik(p, xx), x, h)
        errors.append((name, rel_err(model.jacobian_inverse(p, q, x), fd) / tol))
    value, where = worst("J^-1", errors)
    print(f"worst (relative error / tolerance) of J^-1 vs FD(ik): {value:.2e} ({where})")
    assert value < 1.0, (f"J^-1 vs FD of ik: relative error {value:.3e} x its tolerance "
                         f"(TOL_FIRST = {TOL_FIRST:.0e} x reference.ik_fd_step's growth) at {where}")


def test_jacobian_inverse_vs_fd_of_fk(model):
    """J⁻¹ against the inverse of the FD Jacobian of fk (a second, independent way)."""
    errors = []
    for name, p in ROBOTS:
        q, x, _, _ = sample_states(model, p, N, SEED)
        fd_inv = np.linalg.inv(fd_jacobian_of_fk(model, p, q))
        errors.append((name, rel_err(model.jacobian_inverse(p, q, x), fd_inv)))
    value, where = worst("J^-1", errors)
    assert value < TOL_FIRST, f"J^-1 vs inv(FD of fk): worst relative error {value:.3e} at {where}"


def test_jacobian_inverse_times_jacobian_is_identity(model):
    """Both kernels are evaluated in closed form: the product is the identity to
    rounding, amplified by cond(J) (≤ ~1e3 at the sampler's margin, so ≤ ~2e-13;
    measured 1e-15); 1e-12."""
    errors = []
    for name, p in ROBOTS:
        q, x, _, _ = sample_states(model, p, N, SEED)
        prod = model.jacobian_inverse(p, q, x) @ model.jacobian(p, q, x)
        errors.append((name, rel_err(prod, np.broadcast_to(np.eye(3), prod.shape))
                       * np.sqrt(3.0)))
    value, where = worst("JinvJ", errors)
    print(f"worst ‖J⁻¹J - 1‖: {value:.2e} ({where})")
    assert value < 1e-12, f"‖J⁻¹ J - 1‖ = {value:.3e} at {where}"


def test_jdot_qdot_vs_second_derivative_of_fk(model):
    """J̇q̇ = d²/dt² fk(q + t q̇) at t = 0 (q̈ = 0 along a straight joint path)."""
    errors = []
    for name, p in ROBOTS:
        q, x, qd, _ = sample_states(model, p, N, SEED)
        speed = np.linalg.norm(qd, axis=-1, keepdims=True)
        unit = qd / speed
        fd = ref.central_diff(lambda qq: model.fk(p, qq), q, unit, H_Q, order=2) * speed ** 2
        floor = ref.unpack(p)["l_a"] * speed[:, 0] ** 2
        errors.append((name, rel_err(model.jdot_qdot(p, q, x, qd), fd, floor)))
    value, where = worst("Jdot qdot", errors)
    print(f"worst relative error of J̇q̇ vs FD: {value:.2e} ({where})")
    assert value < TOL_SECOND, f"J̇q̇ vs FD of fk: worst relative error {value:.3e} at {where}"


def test_jdot_qdot_is_quadratic_in_qdot(model):
    """J̇q̇ is a quadratic form in q̇: f(2q̇) = 4 f(q̇) and f(-q̇) = f(q̇)."""
    for name, p in ROBOTS:
        q, x, qd, _ = sample_states(model, p, 50, SEED)
        a = model.jdot_qdot(p, q, x, qd)
        np.testing.assert_allclose(model.jdot_qdot(p, q, x, 2.0 * qd), 4.0 * a,
                                   rtol=1e-12, atol=1e-12 * np.abs(a).max(), err_msg=name)
        np.testing.assert_allclose(model.jdot_qdot(p, q, x, -qd), a,
                                   rtol=1e-12, atol=1e-12 * np.abs(a).max(), err_msg=name)


@pytest.mark.parametrize("name, p", ROBOTS[:2])
def test_fd_step_is_in_its_plateau(model, name, p):
    """The FD estimate of J is insensitive to the step around H_Q (h/2 and 2h
    agree to 1e-9): the chosen step is neither truncation- nor rounding-limited."""
    q, _, _, _ = sample_states(model, p, N, SEED)
    j1 = ref.jacobian_fd(lambda qq: model.fk(p, qq), q, H_Q / 2)
    j2 = ref.jacobian_fd(lambda qq: model.fk(p, qq), q, H_Q * 2)
    assert np.max(rel_err(j1, j2)) < 1e-9
