"""Status codes of the kernels (C and NumPy), as the generator implements them:

* BAD_INPUT (3): a non-finite input or parameter; an invalid parameter
  (l_a or l_b < 1e-15, r_a < 0, r_b < 0, a negative mass or inertia,
  r_forearm outside [0, 1], g < 0, any length, mass, inertia or g > 1e15,
  l_a + l_b <= |r_a - r_b|, i_motor = m_arm = m_elbow = 0); for the kernels
  taking x, an x that does not close the loops with q
  (max_i |‖B_i - C_i‖² - l_b²| / l_b² > 1e-6); finite inputs so large that
  the result overflows.
* UNREACHABLE (1): ik with no real root on some arm; fk where the three
  spheres do not meet (and the dynamics kernels that compute fk themselves).
* SINGULAR (2): type-2, |det[s1 s2 s3]| / l_b³ < 1e-6 (1e-4 where x = fk(q)
  inside), for every kernel but ik, fk and jacobian_inverse; type-1,
  min_i |s_i·b_i| / (l_a l_b) < 1e-6, for jacobian_inverse only; mass_matrix
  when M is not positive definite with margin; forward_dynamics when its
  constrained system is singular; fk and ik within 1e-7 of the fold and the
  reach limit (docs/accuracy.md).
* On every code but OK every output element is NaN.  NumPy: never a warning,
  the status array has the leading shape and is right element by element.

Every test runs on both back ends (fixture ``impl``: one state at a time) and
the batch behaviour of NumPy is tested at the end.  The C wrapper fills the
output with a sentinel before the call, so "all NaN" also proves that every
element was written.
"""


import numpy as np
import pytest

import reference as ref
from conftest import (PURE_TYPE2_ROBOT, PURE_TYPE2_STATE, ROBOT_BY_NAME, TYPE2_ROBOT,
                      TYPE2_STATE, circumradius_of_centres, no_assembly_q, sample_states,
                      type1_singular_state)

OK, UNREACHABLE, SINGULAR, BAD_INPUT = 0, 1, 2, 3
KERNELS = list(ref.KERNELS)
BASE = ROBOT_BY_NAME["autonox_rl5"]
IDX = {name: k for k, name in enumerate(ref.PARAM_NAMES)}
TWO_THIRDS = 2.0 / 3.0


pytestmark = pytest.mark.usefixtures("warnings_are_errors")


def state_args(model, name, p=BASE, k=0):
    """A valid argument list (q/x/qd/... in the kernel's order) for kernel `name`."""
    q, x, qd, qdd = (np.array(a[k]) for a in sample_states(model, p, 8, 3))
    return {
        "ik": [x], "fk": [q],
        "jacobian": [q, x], "jacobian_inverse": [q, x], "mass_matrix": [q, x],
        "gravity": [q, x],
        "jdot_qdot": [q, x, qd], "coriolis": [q, x, qd], "coriolis_matrix": [q, x, qd],
        "inverse_dynamics": [q, qd, qdd], "forward_dynamics": [q, qd, 5.0 * qdd],
    }[name]


def assert_status(impl, name, p, args, want, what=""):
    out, status = getattr(impl, name)(p, *args)
    assert status == want, f"{impl.backend} {name} {what}: status {status}, expected {want}"
    if want != OK:
        assert np.all(np.isnan(out)), f"{impl.backend} {name} {what}: status {status} but {out}"
    else:
        assert np.all(np.isfinite(out)), f"{impl.backend} {name} {what}: OK but {out}"
    return out


# ------------------------------------------------------------------ valid states
@pytest.mark.parametrize("name", KERNELS)
def test_valid_state_is_ok(impl, model, name):
    assert_status(impl, name, BASE, state_args(model, name), OK)


# ------------------------------------------------------------------ BAD_INPUT
@pytest.mark.parametrize("name", KERNELS)
def test_nonfinite_state_input(impl, model, name):
    args = state_args(model, name)
    for a in range(len(args)):
        for comp in range(3):
            for bad in (np.nan, np.inf, -np.inf):
                broken = [np.array(v) for v in args]
                broken[a][comp] = bad
                assert_status(impl, name, BASE, broken, BAD_INPUT,
                              f"argument {a} component {comp} = {bad}")


@pytest.mark.parametrize("name", KERNELS)
def test_nonfinite_parameter(impl, model, name):
    args = state_args(model, name)
    for k in range(12):
        for bad in (np.nan, np.inf, -np.inf):
            p = list(BASE)
            p[k] = bad
            assert_status(impl, name, p, args, BAD_INPUT, f"{ref.PARAM_NAMES[k]} = {bad}")


def with_params(**changes):
    p = list(BASE)
    for key, value in changes.items():
        p[IDX[key]] = value
    return tuple(p)


INVALID_PARAMS = {
    "l_a = 0": with_params(l_a=0.0),
    "l_a < 0": with_params(l_a=-0.42),
    "l_b = 0": with_params(l_b=0.0),
    "l_b < 0": with_params(l_b=-1.055),
    "r_a < 0": with_params(r_a=-1e-3),
    "r_b < 0": with_params(r_b=-1e-3),
    "m_plate < 0": with_params(m_plate=-1e-3),
    "m_payload < 0": with_params(m_payload=-1e-3),
    "m_forearm < 0": with_params(m_forearm=-1e-3),
    "m_arm < 0": with_params(m_arm=-1e-3),
    "m_elbow < 0": with_params(m_elbow=-1e-3),
    "i_motor < 0": with_params(i_motor=-1e-6),
    "r_forearm < 0": with_params(r_forearm=-1e-3),
    "r_forearm > 1": with_params(r_forearm=1.001),
    "g < 0": with_params(g=-9.81),
    # magnitudes outside the kernels' range (deltagen.description.params.SCALE_LIMITS, double)
    "l_a < 1e-15": with_params(l_a=0.9e-15),
    "l_b > 1e15": with_params(l_b=1.1e15),
    "r_a > 1e15": with_params(r_a=1.1e15),
    "m_plate > 1e15": with_params(m_plate=1.1e15),
    "i_motor > 1e15": with_params(i_motor=1.1e15),
    "g > 1e15": with_params(g=1.1e15),
    # no inertia about the motor axes: M = m_nt J^T J is singular at every type-1 state
    "i_motor = m_arm = m_elbow = 0": with_params(i_motor=0.0, m_arm=0.0, m_elbow=0.0),
    "every mass and inertia 0": tuple(BASE[:4]) + (0.0,) * 6 + (TWO_THIRDS, 9.81),
    # exactly representable: 0.5 + 1.5 = 2.0 - 0.0
    "l_a + l_b = r_a - r_b": with_params(r_a=2.0, r_b=0.0, l_a=0.5, l_b=1.5),
    "l_a + l_b < r_a - r_b": with_params(r_a=2.0),
    "l_a + l_b = r_b - r_a": with_params(r_a=0.0, r_b=2.0, l_a=0.5, l_b=1.5),
}


@pytest.mark.parametrize("rule", list(INVALID_PARAMS))
def test_invalid_parameter(impl, model, rule):
    p = INVALID_PARAMS[rule]
    for name in KERNELS:
        assert_status(impl, name, p, state_args(model, name), BAD_INPUT, rule)


VALID_EDGES = {
    "r_forearm = 0": with_params(r_forearm=0.0),
    "r_forearm = 1": with_params(r_forearm=1.0),
    "g = 0": with_params(g=0.0),
    "m_payload = 0, m_plate = 0": with_params(m_payload=0.0, m_plate=0.0),
    # m_b = 0 (no arm mass at all): r_Gb = 0/0 in the conventions' formula, but
    # only m_b r_Gb = 0 enters the model, which must stay finite.
    "m_b = 0": with_params(m_arm=0.0, m_elbow=0.0, r_forearm=0.0),
}


@pytest.mark.parametrize("edge", list(VALID_EDGES))
def test_edge_of_the_valid_parameters_is_ok(impl, model, edge):
    p = VALID_EDGES[edge]
    for name in KERNELS:
        assert_status(impl, name, p, state_args(model, name), OK, edge)


def shift_to_residual(p, q, x, target):
    """x moved along z so that the closure residual is `target` (bisection on
    the reference residual, which grows monotonically with the shift here)."""
    lo, hi = 0.0, 1e-2 * ref.unpack(p)["l_b"]
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if ref.closure_residual(p, q, x + [0.0, 0.0, mid]) < target:
            lo = mid
        else:
            hi = mid
    return x + [0.0, 0.0, lo]


@pytest.mark.parametrize("name", ref.KERNELS_WITH_X)
def test_x_inconsistent_with_q(impl, model, name):
    """Residual 1e-5 (10x over the 1e-6 threshold) -> BAD_INPUT; residual 1e-7
    (10x under it) -> OK: the threshold is where the contract puts it."""
    args = state_args(model, name)
    q, x = args[0], args[1]
    far = shift_to_residual(BASE, q, x, 1e-5)
    near = shift_to_residual(BASE, q, x, 1e-7)
    assert 0.9e-5 < ref.closure_residual(BASE, q, far) < 1.1e-5
    assert_status(impl, name, BASE, [q, far] + args[2:], BAD_INPUT, "residual 1e-5")
    assert_status(impl, name, BASE, [q, near] + args[2:], OK, "residual 1e-7")
    assert_status(impl, name, BASE, [q, x + [0.0, 0.0, 0.1]] + args[2:], BAD_INPUT,
                  "x 10 cm off")


# ------------------------------------------------------------------ UNREACHABLE
def test_ik_unreachable(impl):
    v = ref.unpack(BASE)
    far_below = [0.0, 0.0, -3.0 * (v["l_a"] + v["l_b"] + v["r_a"])]
    assert_status(impl, "ik", BASE, [far_below], UNREACHABLE, "far below")
    # out of reach of arm 1 only (far out along -x, away from motor 1, at mid height)
    one_arm = [-(v["l_a"] + v["l_b"]), 0.0, -0.5]
    assert np.isnan(ref.ik_closed_form(BASE, one_arm)).any()
    assert_status(impl, "ik", BASE, [one_arm], UNREACHABLE, "one arm out of reach")


def test_fk_no_assembly(impl):
    p, q = no_assembly_q()
    assert circumradius_of_centres(p, q) > 1.2 * ref.unpack(p)["l_b"], "test premise"
    assert np.isnan(ref.fk_newton(p, q)).all(), "test premise (reference)"
    assert_status(impl, "fk", p, [q], UNREACHABLE, "spheres do not meet")
    for name in ("inverse_dynamics", "forward_dynamics"):
        # these compute fk themselves: no assembly is UNREACHABLE for them too
        assert_status(impl, name, p, [q, np.ones(3), np.ones(3)], UNREACHABLE, "no assembly")


# ------------------------------------------------------------------ SINGULAR
def test_type2_example_of_the_contract(impl):
    """q = 0, x = 0, all forearms horizontal: det S = 0, and s_i ⟂ b_i too.
    Every kernel taking x reports SINGULAR.  inverse/forward dynamics compute
    x = fk(q) themselves; at a type-2 pose the two fk solutions coincide (the
    spheres are tangent), so whether fk finds the double point or misses it by
    one rounding is not decidable: SINGULAR or UNREACHABLE, never OK."""
    p, (q, x) = TYPE2_ROBOT, TYPE2_STATE
    assert ref.sing_type2(p, q, x) < 1e-15 and ref.closure_residual(p, q, x) < 1e-15
    qd = np.array([0.5, -1.0, 2.0])
    for name in ref.KERNELS_WITH_X:
        extra = [qd] if ref.KERNELS[name][0] == 3 else []
        assert_status(impl, name, p, [q, x] + extra, SINGULAR, "type-2 example")
    for name in ("inverse_dynamics", "forward_dynamics"):
        out, status = getattr(impl, name)(p, q, qd, qd)
        assert status in (SINGULAR, UNREACHABLE), f"{impl.backend} {name}: status {status}"
        assert np.all(np.isnan(out))


def test_pure_type2_singularity(impl):
    """Forearms horizontal at q = 0.5: type-2 but not type-1.  SINGULAR for every
    kernel of the type-2 list; jacobian_inverse (type-1 only) stays OK."""
    p, (q, x) = PURE_TYPE2_ROBOT, PURE_TYPE2_STATE
    assert ref.sing_type2(p, q, x) < 1e-12 and ref.closure_residual(p, q, x) < 1e-12
    assert ref.sing_type1(p, q, x) > 0.1
    qd = np.array([0.5, -1.0, 2.0])
    for name in ref.KERNELS_WITH_X:
        extra = [qd] if ref.KERNELS[name][0] == 3 else []
        want = OK if name == "jacobian_inverse" else SINGULAR
        assert_status(impl, name, p, [q, x] + extra, want, "pure type-2")


def test_type1_singularity(impl):
    """Forearm 1 aligned with arm 1: s_1·b_1 = 0.  SINGULAR for jacobian_inverse
    only; J (with a zero column), M, c, g... are regular: OK."""
    p = BASE
    q, x = type1_singular_state(p)
    assert ref.sing_type1(p, q, x) < 1e-12 and ref.closure_residual(p, q, x) < 1e-12
    qd = np.array([0.5, -1.0, 2.0])
    for name in ref.KERNELS_WITH_X:
        extra = [qd] if ref.KERNELS[name][0] == 3 else []
        want = SINGULAR if name == "jacobian_inverse" else OK
        out = assert_status(impl, name, p, [q, x] + extra, want, "type-1")
        if name == "jacobian":
            assert np.max(np.abs(out[:, 0])) < 1e-9 * np.max(np.abs(out)), "J[:, 0] = 0 at type-1"
    for name in ("inverse_dynamics", "forward_dynamics"):
        assert_status(impl, name, p, [q, qd, qd], OK, "type-1")


def test_mass_matrix_ok_is_positive_definite(impl, model):
    """RL5 geometry with the plate mass and a motor inertia of 1e-30 kg m^2 only
    (valid: the arm inertia is positive, but M = m_nt J^T J + 1e-30 is singular
    to working precision near type 1).  At the state where M = 0 + m_plate J^T J
    had an eigenvalue of -2.8e-18 with DELTA_OK, and at sampled states, every M
    returned with OK is positive definite, and the near-singular one is SINGULAR."""
    p = tuple(BASE[:4]) + (BASE[4], 0.0, 0.0, 0.0, 0.0, 1e-30, TWO_THIRDS, 9.81)
    q0 = np.array([-0.983974377387692, -1.311970827729408, -0.685490600406397])
    qs, xs, _, _ = sample_states(model, BASE, 16, 3)
    statuses = []
    for q, x in [(q0, model.fk(BASE, q0))] + list(zip(qs, xs)):
        mass, status = impl.mass_matrix(p, np.array(q), np.array(x))
        statuses.append(status)
        if status == OK:
            assert np.min(np.linalg.eigvalsh(mass.reshape(3, 3))) > 0.0
        else:
            assert status == SINGULAR and np.all(np.isnan(mass))
    assert statuses[0] == SINGULAR and OK in statuses


def test_forward_dynamics_accepts_a_regular_m_with_spread_eigenvalues(impl, model):
    """RL5 with arms 2 and 3 far apart: M's eigenvalues 1.03, 1.33, 6238 (cond 6e3,
    harmless for the solve), type-2 measure 1e-2.  det M / (tr M / 3)^3 = 9.5e-7
    would call it singular; the M check must not: forward dynamics is OK and
    inverts inverse dynamics."""
    q, qd, qdd = np.array([1.45402, 2.37634, -0.62731]), np.array([0.3, 0.1, -0.2]), \
        np.array([1.0, -2.0, 0.5])
    x = assert_status(impl, "fk", BASE, [q], OK)
    mass = assert_status(impl, "mass_matrix", BASE, [q, x], OK).reshape(3, 3)
    assert np.linalg.det(mass) / (np.trace(mass) / 3) ** 3 < 1e-6     # the case in question
    assert np.linalg.cond(mass) < 1e4
    tau = assert_status(impl, "inverse_dynamics", BASE, [q, qd, qdd], OK)
    back = assert_status(impl, "forward_dynamics", BASE, [q, qd, tau], OK)
    np.testing.assert_allclose(back, qdd, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name, index, value", [
    ("inverse_dynamics", 1, [1e200, 0.0, 0.0]),      # q-dot squared overflows
    ("coriolis", 2, [1e300, 0.0, 0.0]),
    # tau = 1e308 no longer overflows (q-ddot = A^-1 (f + C^T lambda) stays ~1e308)
    ("forward_dynamics", 1, [1e200, 0.0, 0.0]),      # q-dot squared overflows
])
def test_overflow_is_bad_input(impl, model, name, index, value):
    """Finite inputs so large that the result overflows are BAD_INPUT with NaN (the
    state is not singular: its measures are fine)."""
    args = state_args(model, name)
    q = args[0]
    x = model.fk(BASE, q)
    type1, type2, _ = model.singularity_measures(BASE, q, x)
    assert min(type1, type2) > 1e-3                     # far from both singularities
    args[index] = np.array(value)
    assert_status(impl, name, BASE, args, BAD_INPUT, f"argument {index} = {value}")


# ------------------------------------------------------------------ NumPy batches
def test_empty_batches_keep_their_shapes(model):
    """Zero states in, zero states out, with the trailing shape of the output."""
    p = BASE
    x, status = model.fk_with_status(p, np.zeros((0, 3)))
    assert x.shape == (0, 3) and status.shape == (0,)
    mass, status = model.mass_matrix_with_status(p, np.zeros((5, 0, 3)), np.zeros((5, 0, 3)))
    assert mass.shape == (5, 0, 3, 3) and status.shape == (5, 0)
    tau = model.inverse_dynamics(p, np.zeros((0, 3)), np.zeros(3), np.zeros(3))
    assert tau.shape == (0, 3)


def test_masked_states_are_refused_by_name(model):
    """numpy.asarray would drop the mask and compute on the hidden values."""
    q = np.ma.masked_array(np.zeros((2, 3)), mask=[[False] * 3, [True, False, False]])
    with pytest.raises(ValueError, match="q is a masked array with masked entries"):
        model.fk(BASE, q)
    x = model.fk(BASE, np.ma.masked_array(np.zeros((2, 3))))   # nothing masked: fine
    assert x.shape == (2, 3) and np.isfinite(x).all()


def test_module_constants(model):
    assert (model.OK, model.UNREACHABLE, model.SINGULAR, model.BAD_INPUT) == (0, 1, 2, 3)
    assert tuple(model.PARAMS) == ref.PARAM_NAMES


def test_mixed_batch_statuses(model):
    """One (2, 3)-batch per kernel holding OK, BAD_INPUT (NaN, inconsistent x),
    SINGULAR and ordinary states: the status array has the leading shape, every
    element is right, the non-OK rows are NaN and the OK rows equal the
    one-state results."""
    p = BASE
    q, x, qd, qdd = (np.array(a) for a in sample_states(model, p, 8, 3))
    qs, xs = type1_singular_state(p)
    for name in KERNELS:
        n_in = ref.KERNELS[name][0]
        rows, want = [], []
        for k in range(3):                       # ordinary states
            rows.append(state_args(model, name, p, k))
            want.append(OK)
        broken = [np.array(v) for v in state_args(model, name, p, 3)]
        broken[-1][1] = np.nan                   # NaN in the last argument
        rows.append(broken)
        want.append(BAD_INPUT)
        if name in ref.KERNELS_WITH_X:
            a = state_args(model, name, p, 4)
            rows.append([a[0], a[1] + [0.0, 0.0, 0.05]] + a[2:])
            want.append(BAD_INPUT)
            rows.append([qs, xs] + ([qd[0]] if n_in == 3 else []))
            want.append(SINGULAR if name == "jacobian_inverse" else OK)
        elif name == "ik":
            rows.append([np.array([0.0, 0.0, -10.0])])
            want.append(UNREACHABLE)
            rows.append([x[5]])
            want.append(OK)
        elif name == "fk":
            rows.append([no_assembly_q()[1]])
            want.append(UNREACHABLE)
            rows.append([q[5]])
            want.append(OK)
        else:
            rows.append([no_assembly_q()[1], qd[0], qdd[0]])
            want.append(UNREACHABLE)
            rows.append(state_args(model, name, p, 5))
            want.append(OK)
        args = [np.stack([r[a] for r in rows]).reshape(2, 3, 3) for a in range(n_in)]
        out, status = getattr(model, name + "_with_status")(p, *args)
        status = np.asarray(status)
        out = np.asarray(out)
        assert status.shape == (2, 3), f"{name}: status shape {status.shape}"
        assert np.issubdtype(status.dtype, np.integer), f"{name}: status dtype {status.dtype}"
        assert out.shape == (2, 3) + ref.KERNELS[name][1]
        np.testing.assert_array_equal(status.ravel(), want, err_msg=name)
        flat = out.reshape((6,) + ref.KERNELS[name][1])
        plain = getattr(model, name)(p, *args).reshape(flat.shape)
        for j, w in enumerate(want):
            if w == OK:
                one, s1 = getattr(model, name + "_with_status")(p, *rows[j])
                assert int(s1) == OK
                np.testing.assert_allclose(flat[j], one, rtol=1e-13, atol=1e-300, err_msg=name)
                np.testing.assert_array_equal(plain[j], flat[j], err_msg=f"{name} plain")
            else:
                assert np.all(np.isnan(flat[j])), f"{name}: row {j} status {w} not NaN"
                assert np.all(np.isnan(plain[j])), f"{name} plain: row {j} not NaN"


def test_million_states_without_warnings(model):
    """The contract's "one call evaluates a million states": 1e6 random (mostly
    unreachable or inconsistent) states through fk, ik and jacobian without a
    single warning; statuses cover OK and non-OK."""
    rng = np.random.default_rng(1)
    q = rng.uniform(-4, 4, size=(1_000_000, 3))
    x, st = model.fk_with_status(BASE, q)
    assert set(np.unique(st)) <= {OK, UNREACHABLE} and (st == OK).any() and (st != OK).any()
    qq, st2 = model.ik_with_status(BASE, rng.uniform(-2, 2, size=(1_000_000, 3)))
    assert (st2 == UNREACHABLE).any() and (st2 == OK).any()
    jac, st3 = model.jacobian_with_status(BASE, q, np.where(np.isfinite(x), x, 0.0))
    assert np.all((st3 == OK) | (st3 == SINGULAR) | (st3 == BAD_INPUT))
    assert np.array_equal(np.isnan(jac).all(axis=(-1, -2)), st3 != OK)
