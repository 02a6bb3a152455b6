"""Property-based tests (hypothesis, derandomised) over random robots and states.

Status codes must appear exactly where independent geometry says there is no
solution, round trips must hold wherever there is one, and no output may be
finite where the status is not OK.
"""

from __future__ import annotations

import warnings

import numpy as np
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import reference as ref
from conftest import circumradius_of_centres
from deltagen.api import ik_reach_gap
from deltagen.description.params import ImplausibleParameterWarning, RobotParams

SETTINGS = settings(max_examples=300, derandomize=True, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


@st.composite
def robots(draw):
    """Valid Deltas: radii, arm and forearm of any proportion that can close, masses
    up to 5 kg whatever the size."""
    r_a = draw(st.floats(0.05, 0.5))
    r_b = draw(st.floats(0.0, 0.9)) * r_a
    l_a = draw(st.floats(0.05, 0.8))
    l_b = draw(st.floats(0.5, 4.0)) * l_a
    assume(l_a + l_b > abs(r_a - r_b) * 1.01)
    # each mass 0 or within the kernels' range (params.NONZERO_MINIMUM)
    masses = [draw(st.one_of(st.just(0.0), st.floats(1e-15, 5.0))) for _ in range(5)]
    i_motor = draw(st.floats(1e-4, 1.0))
    r = draw(st.floats(0.0, 1.0))
    return valid_robot(r_a, r_b, l_a, l_b, *masses, i_motor, r, 9.81).as_tuple()


def valid_robot(*p: float) -> RobotParams:
    """RobotParams(*p) without the mass plausibility warning: the drawn robots
    are valid (RobotParams raises otherwise) but not always plausible (15 kg
    of arms on a 5 cm Delta), and the kernels' properties hold for any valid one."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ImplausibleParameterWarning)
        return RobotParams(*p)


angles = st.lists(st.floats(-np.pi, np.pi), min_size=3, max_size=3).map(np.array)
# Where elbows-out assemblies live on every robot (arms from 30 deg up to 70 deg down):
# drawing there keeps the round-trip test from discarding most examples.
working_angles = st.lists(st.floats(-0.5, 1.2), min_size=3, max_size=3).map(np.array)


@SETTINGS
@given(p=robots(), q=angles)
def test_fk_fails_exactly_where_the_spheres_do_not_meet(model, p, q):
    """UNREACHABLE iff the circumradius of the sphere centres exceeds l_b."""
    radius = circumradius_of_centres(p, q)
    assume(abs(radius - p[3]) > 1e-9 * p[3] and np.isfinite(radius))
    x, status = model.fk_with_status(p, q)
    if radius > p[3]:
        assert status == model.UNREACHABLE and np.isnan(x).all()
    else:
        assume(status != model.SINGULAR)
        assert status == model.OK
        assert np.abs(ref.closure_residual(p, q, x)).max() < 1e-9 * p[3] ** 2


@SETTINGS
@given(p=robots(), x=st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3).map(np.array))
def test_ik_fails_exactly_where_an_arm_cannot_reach(model, p, x):
    """UNREACHABLE iff some arm's elbow circle stays farther than l_b from x (or nearer)."""
    params = valid_robot(*p)
    _, gap = ik_reach_gap(params, x)
    assume(abs(gap) > 1e-9 * p[3])
    q, status = model.ik_with_status(p, x)
    if gap > 0:
        assert status == model.UNREACHABLE and np.isnan(q).all()
    else:
        assume(status != model.SINGULAR)
        assert status == model.OK
        assert np.abs(ref.closure_residual(p, q, x)).max() < 1e-9 * p[3] ** 2


@SETTINGS
@given(p=robots(), q=working_angles)
def test_ik_of_fk_returns_q_for_elbows_out_angles(model, p, q):
    x, status = model.fk_with_status(p, q)
    assume(status == model.OK)
    sb = np.sum(ref.s_vectors(p, q, x) * ref.b_vectors(p, q), axis=-1)
    assume(np.all(sb < -1e-6 * p[2] * p[3]))          # elbows out, off the boundary
    q2, status2 = model.ik_with_status(p, x)
    assert status2 == model.OK
    np.testing.assert_allclose(q2, q, atol=1e-6)


@SETTINGS
@given(p=robots(), q=angles)
def test_fk_of_ik_returns_x_or_its_mirror_above(model, p, q):
    """FK picks the lower of the two assemblies: fk(ik(x)) is x, or x was the upper one."""
    x = ref.fk_newton(p, q)
    assume(np.all(np.isfinite(x)))
    q2, status = model.ik_with_status(p, x)
    assume(status == model.OK)
    x2, status2 = model.fk_with_status(p, q2)
    assume(status2 == model.OK)
    if not np.allclose(x2, x, atol=1e-8):
        assert x2[2] < x[2]
        assert np.abs(ref.closure_residual(p, q2, x2)).max() < 1e-9 * p[3] ** 2


any_float = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                      st.sampled_from([0.0, -0.0, 1e-300, 1e300, np.nan, np.inf]))
vectors = st.lists(any_float, min_size=3, max_size=3).map(np.array)


@SETTINGS
@given(p=robots(), a=vectors, b=vectors, c=vectors, perturb=st.booleans())
def test_no_finite_output_where_status_is_not_ok(model, p, a, b, c, perturb):
    """Every kernel on arbitrary floats: OK comes with finite values, anything else NaN."""
    if perturb:
        a = np.nan_to_num(a) % (2 * np.pi)
        b = model.fk(p, a)
    for name in ("ik", "fk", "jacobian", "jacobian_inverse", "singularity_measures",
                 "jdot_qdot", "mass_matrix", "coriolis", "coriolis_matrix", "gravity",
                 "inverse_dynamics", "forward_dynamics"):
        fn = getattr(model, f"{name}_with_status")
        n_args = fn.__code__.co_argcount - 1
        out, status = fn(p, *(a, b, c)[:n_args])
        assert status in (0, 1, 2, 3)
        assert np.isfinite(out).all() if status == 0 else np.isnan(out).all()
