"""The public contract of the linear Delta (delta_linear_ in C, delta_linear_model.py):
C against NumPy for every kernel, the Lagrange path against the virtual-work path,
the parameter rules, the statuses at the reach limit and at both singularity kinds,
and DELTA_OK implying a normwise relative error <= 1e-6 against the 50-digit
evaluation of the same programs (truth.py), on states bisected towards both limits.
"""

from __future__ import annotations

import ctypes
import functools
import inspect

import numpy as np
import pytest

import linear_reference as lref
from conftest import (LINEAR_ROBOTS, LinearParams, linear_boundary_states, outputs_side_by_side,
                      sample_linear_states)
from deltagen.derivation import lagrange
from deltagen.derivation.linear_energy import LINEAR_ENERGY
from deltagen.lowering import sx as lowering
from deltagen.specs import kernels, linear_kernels
from truth import KernelTruth, relative_error

OK, UNREACHABLE, SINGULAR, BAD_INPUT = 0, 1, 2, 3
BOUND = 1e-6
PREFIX = "delta_linear"


def _c_call(lib, spec, p, *states):
    """One state through the C kernel: (outputs side by side, status); a sentinel
    checks that every element is written."""
    fn = lib[f"{PREFIX}_{spec.name}"]
    dbl = ctypes.POINTER(ctypes.c_double)
    ins = [np.ascontiguousarray(s, dtype=np.float64).reshape(-1) for s in states]
    out = np.full(spec.output_size, 12345.0)
    parts = [out[sl] for sl in spec.output_slices]
    status = fn(ctypes.byref(LinearParams(*map(float, p))),
                *[a.ctypes.data_as(dbl) for a in ins], *[a.ctypes.data_as(dbl) for a in parts])
    return out, int(status)


def _numpy_call(module, name, p, *states):
    out, status = getattr(module, name + "_with_status")(p, *states)
    return outputs_side_by_side(out, status).reshape(-1), int(status)


@functools.lru_cache(maxsize=None)
def _specs():
    return {k.name: k for k in KernelTruth.of("linear").model.kernels}


def _pool(module, p, q, x, qd, qdd):
    return {"q": q, "x": x, "qd": qd, "qdd": qdd,
            "tau": module.inverse_dynamics(p, q, qd, qdd)}


def _arguments(module, name):
    return list(inspect.signature(getattr(module, name)).parameters)[1:]


@pytest.mark.parametrize("robot", LINEAR_ROBOTS, ids=[n for n, _ in LINEAR_ROBOTS])
def test_c_matches_numpy_for_every_kernel(linear_model, c_library, robot):
    """Batch C against NumPy on the sampled states, relative to each output's largest
    value: both evaluate the same expressions (a few ulps apart)."""
    _, p = robot
    q, x, qd, qdd = sample_linear_states(p, 30, 3)
    pool = _pool(linear_model, p, q, x, qd, qdd)
    names = sorted(n[:-12] for n in dir(linear_model) if n.endswith("_with_status"))
    assert set(names) == set(_specs()), "every kernel of the model is emitted in NumPy"
    dbl = ctypes.POINTER(ctypes.c_double)
    for name in names:
        ins = [np.ascontiguousarray(pool[a]) for a in _arguments(linear_model, name)]
        want = outputs_side_by_side(*getattr(linear_model, name + "_with_status")(p, *ins))
        spec = _specs()[name]
        outs = [np.full((len(q), sl.stop - sl.start), np.nan) for sl in spec.output_slices]
        status = c_library[f"{PREFIX}_{name}_batch"](
            ctypes.byref(LinearParams(*p)), ctypes.c_size_t(len(q)),
            *[a.ctypes.data_as(dbl) for a in ins + outs])
        assert status == OK, name
        got = np.concatenate(outs, axis=-1)
        assert np.max(np.abs(got - want)) <= 1e-12 * np.abs(want).max(), name


@pytest.fixture(scope="module")
def lagrange_linear():
    """The dynamics kernels of the linear model through lagrange.py (its bodies as energies)."""
    core = {k.name: k for k in linear_kernels.LINEAR_KERNELS}
    funs = {}
    for name, builder in lagrange.DYNAMICS_BUILDERS.items():
        kd = core[name]
        spec = kernels.build_kernel(kernels.KernelDef(
            name, kd.inputs, kd.outputs, kd.equation, kd.doc,
            functools.partial(builder, LINEAR_ENERGY)),
            linear_kernels.LINEAR, linear_kernels.PORTS)
        funs[name] = (kd.inputs, lowering.lower_kernel(spec, f"lagrange_linear_{name}").function)
    return funs


@pytest.mark.parametrize("name", [n for n in lagrange.DYNAMICS_BUILDERS
                                  if n != "forward_dynamics"])
def test_lagrange_path_equals_virtual_work(linear_model, lagrange_linear, name):
    """M, c, C, g and tau from the energies (G^T A G, ...) equal Codourey's virtual-work
    form of the emitted kernels to round-off, on every linear robot."""
    inputs, fun = lagrange_linear[name]
    for robot_name, p in LINEAR_ROBOTS:
        q, x, qd, qdd = sample_linear_states(p, 20, 9)
        values = _pool(linear_model, p, q, x, qd, qdd)
        args = [values[n] for n in inputs]
        got = np.asarray(fun.map(len(q))(np.array(p), *[a.T for a in args])[0]).T
        want = getattr(linear_model, name)(p, *args).reshape(len(q), -1)
        err = np.max(np.abs(got - want) / np.max(np.abs(want), axis=-1, keepdims=True))
        assert err < 1e-13, f"{robot_name}: {name} differs by {err:.2e}"


# ------------------------------------------------------------------ parameter rules
BROKEN = [
    ("l_b", 0.1, "l_b <= |r_a - r_b|"), ("m_carriage", 0.0, "no carriage mass, r_forearm 0"),
    ("m_plate", -1.0, "negative mass"), ("r_forearm", 1.5, "r_forearm > 1"),
    ("g", float("nan"), "NaN"), ("m_payload", 1e-20, "a mass below the smallest nonzero"),
    ("r_a", float("inf"), "infinite"),
]


@pytest.mark.parametrize("field,value,why", BROKEN, ids=[b[2] for b in BROKEN])
def test_broken_parameter_rules_are_bad_input_in_c_numpy_and_python(
        linear_model, c_library, field, value, why):
    from deltagen.description.linear_params import LINEAR_PARAM_NAMES, LinearRobotParams
    from deltagen.description.params import RobotDescriptionError

    base = dict(zip(LINEAR_PARAM_NAMES, LINEAR_ROBOTS[1][1]))
    base[field] = value
    if field == "m_carriage":
        base["r_forearm"] = 0.0
    p = tuple(base.values())
    x = np.array([0.01, 0.02, 0.0])
    assert _c_call(c_library, _specs()["ik"], p, x)[1] == BAD_INPUT
    out, status = linear_model.ik_with_status(p, x)
    assert status == BAD_INPUT and np.all(np.isnan(out))
    with pytest.raises(RobotDescriptionError, match=field):
        LinearRobotParams(**base)


def test_the_check_robot_passes_every_rule():
    from deltagen.description.linear_params import (CHECK_LINEAR_ROBOT, LINEAR_PARAM_NAMES,
                                                    LinearRobotParams)

    assert LinearRobotParams(**dict(zip(LINEAR_PARAM_NAMES, CHECK_LINEAR_ROBOT))).as_tuple() \
        == CHECK_LINEAR_ROBOT


# ------------------------------------------------------------------ statuses
def _to_reach_limit(p, x0, direction, chain_ok):
    """The plate point on the segment from x0 along direction where a chain's d_i
    reaches l_b, bisected to double precision (the OK end)."""
    lo, hi = 0.0, 4.0 * p[2]
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if chain_ok(x0 + mid * direction) else (lo, mid)
    return x0 + lo * direction, x0 + hi * direction


@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_statuses_at_the_reach_limit_and_a_forearm_perpendicular_to_its_rail(
        linear_model, c_library, backend):
    """Beyond the reach limit ik is UNREACHABLE; at it (w_i = 0, the forearm
    horizontal: type 1) ik and jacobian_inverse are SINGULAR, jacobian is OK
    (type 1 leaves J finite); a little inside, every one is OK."""
    _, p = LINEAR_ROBOTS[0]
    call = ((lambda n, *s: _numpy_call(linear_model, n, p, *s)) if backend == "numpy"
            else (lambda n, *s: _c_call(c_library, _specs()[n], p, *s)))
    x0, d = np.zeros(3), np.array([1.0, 0.3, 0.0]) / np.hypot(1, 0.3)
    inside, outside = _to_reach_limit(p, x0, d, lambda x: np.all(np.isfinite(lref.ik(p, x))))
    # within an ulp of the limit rounding decides between the two; 1e-9 l_b beyond it does not
    assert call("ik", outside + 1e-9 * p[2] * d)[1] == UNREACHABLE
    assert call("ik", inside)[1] == SINGULAR
    q_limit = lref.ik(p, inside)
    assert np.isfinite(q_limit).all() and lref.sing_type1(p, q_limit, inside) < 1e-7
    assert call("jacobian_inverse", q_limit, inside)[1] == SINGULAR
    assert call("singularity_measures", q_limit, inside)[0][0] < 1e-7
    assert call("jacobian", q_limit, inside)[1] == OK
    near = 0.999 * inside
    q_near = lref.ik(p, near)
    for name, args in (("ik", (near,)), ("jacobian_inverse", (q_near, near)),
                       ("jacobian", (q_near, near)), ("fk", (q_near,))):
        out, status = call(name, *args)
        assert status == OK, name
    out, status = call("singularity_measures", q_near, near)
    assert out[0] == pytest.approx(lref.sing_type1(p, q_near, near), rel=1e-12)


@pytest.mark.parametrize("backend", ["numpy", "c"])
def test_statuses_at_the_fold_a_type_2_singularity(linear_model, c_library, backend):
    """q walked until the spheres stop meeting: just outside fk is UNREACHABLE,
    just inside (the plate in the plane of the sphere centres) fk and every kernel
    that solves with S are SINGULAR; x handed in off the closure is BAD_INPUT."""
    _, p = LINEAR_ROBOTS[1]
    call = ((lambda n, *s: _numpy_call(linear_model, n, p, *s)) if backend == "numpy"
            else (lambda n, *s: _c_call(c_library, _specs()[n], p, *s)))
    q0, x0, _, _ = sample_linear_states(p, 1, 21)
    q0, x0 = np.array(q0[0]), np.array(x0[0])
    d = np.array([1.0, -0.5, -0.5]) / np.sqrt(1.5)
    lo, hi = 0.0, 4.0 * p[2]
    assert call("fk", q0 + hi * d)[1] == UNREACHABLE
    for _ in range(200):       # the edge of the assembly, by the kernel's own verdict
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if call("fk", q0 + mid * d)[1] != UNREACHABLE else (lo, mid)
    q_fold = q0 + lo * d
    assert call("fk", q_fold)[1] == SINGULAR, "the fold check fires before the spheres part"
    x_fold = lref.fk_newton(p, q_fold)
    assert lref.sing_type2(p, q_fold, x_fold) < 1e-6, "the edge is the fold (type 2)"
    q_in = q0 + 0.9 * lo * d
    assert call("fk", q_in)[1] == OK
    assert lref.sing_type2(p, q_in, lref.fk_newton(p, q_in)) > 1e-3
    for name in ("jacobian", "mass_matrix", "gravity"):
        assert call(name, q_fold, x_fold)[1] == SINGULAR, name
    for name in ("inverse_dynamics", "forward_dynamics"):
        assert call(name, q_fold, np.zeros(3), np.zeros(3))[1] == SINGULAR, name
    assert call("jacobian", q0, x0)[1] == OK
    assert call("jacobian", q0, x0 + np.array([0.0, 0.0, 1e-3 * p[2]]))[1] == BAD_INPUT


# ------------------------------------------------------------------ accuracy contract
def _error(name, p, out, exact):
    """fk against max(|x|, l_b), ik against max(|q|, l_b) (heights near 0 are sums of
    l_b-sized terms), everything else normwise relative."""
    floor = p[2] if name in ("fk", "ik") else 0.0
    return relative_error(out, exact, floor=floor)


def _accuracy_states(model, p):
    """(q, x, qd, w): states bisected towards the assembly and the reach limit."""
    rng = np.random.default_rng(17)
    states = []
    for limit in ("assembly", "reach"):
        q = linear_boundary_states(model, p, 2, 29, limit)[::2]
        x = model.fk(p, q)
        keep = np.all(np.isfinite(x), axis=1)
        for qi, xi in zip(q[keep], x[keep]):
            states.append((qi, xi, rng.uniform(-0.5, 0.5, 3), rng.uniform(-10, 10, 3)))
    return states


@pytest.mark.parametrize("robot", LINEAR_ROBOTS, ids=[n for n, _ in LINEAR_ROBOTS])
def test_ok_implies_within_the_bound_near_both_singularities(linear_model, c_library, robot):
    _, p = robot
    truth = KernelTruth.of("linear")
    worst, failures, checked = {}, [], 0
    for q, x, qd, w in _accuracy_states(linear_model, p):
        pool = {"q": q, "x": x, "qd": qd, "qdd": w, "tau": w}
        for name, spec in _specs().items():
            args = [pool[a] for a in _arguments(linear_model, name)]
            exact, _ = truth.evaluate(name, p, *args)
            for label, (out, status) in (("C", _c_call(c_library, spec, p, *args)),
                                         ("numpy", _numpy_call(linear_model, name, p, *args))):
                if status != OK:
                    continue
                checked += 1
                err = _error(name, p, out, exact.reshape(-1))
                worst[name] = max(worst.get(name, 0.0), err)
                if not err <= BOUND:
                    failures.append((label, name, q.tolist(), x.tolist(), err))
    print(f"\nworst relative error with OK ({robot[0]}):",
          ", ".join(f"{k} {v:.1e}" for k, v in sorted(worst.items())))
    assert checked > 200
    assert not failures, failures[:3]
    assert set(worst) == set(_specs())


def test_the_checks_of_the_cli_use_linear_states_and_parameters(linear_model, c_library):
    """check.sample_states gives a linear module linear states, and both the
    finite-difference self-check and C against NumPy hold on the check robot."""
    from deltagen.checking import check
    from deltagen.description.linear_params import CHECK_LINEAR_ROBOT

    q, x, qd = check.sample_states(linear_model, CHECK_LINEAR_ROBOT, 50, 1)
    assert len(q) == 50
    assert np.max(np.abs(lref.ik(CHECK_LINEAR_ROBOT, x) - q)) < 1e-12
    errors = check.fd_self_check(linear_model, CHECK_LINEAR_ROBOT)
    assert errors.pop("states") == 200 and max(errors.values()) < 1e-6, errors
    worst = check.c_vs_numpy(None, linear_model, PREFIX, CHECK_LINEAR_ROBOT, lib=c_library)
    assert set(worst) == set(_specs()) and max(worst.values()) < 1e-12, worst


@pytest.mark.parametrize("length,mass", [(1e-12, 1e-12), (1e12, 1e12), (1e-3, 1e9)])
def test_every_kernel_is_ok_and_accurate_far_from_si_scale(linear_model, c_library, length,
                                                           mass):
    """A linear robot in another unit of length and mass: the checks are scale-free, so
    every kernel still gives OK, within the bound of the 50-digit truth."""
    base = LINEAR_ROBOTS[1][1]
    p = (*(v * length for v in base[:3]), *(m * mass for m in base[3:7]), base[7], base[8])
    truth = KernelTruth.of("linear")
    q0, x0, qd0, qdd0 = sample_linear_states(base, 3, 1)
    for q, x, qd, w in zip(q0 * length, x0 * length, qd0 * length, qdd0 * length):
        pool = {"q": q, "x": x, "qd": qd, "qdd": w, "tau": np.array([1.0, 2.0, 3.0]) * mass}
        for name, spec in _specs().items():
            args = [pool[a] for a in _arguments(linear_model, name)]
            exact, _ = truth.evaluate(name, p, *args)
            for out, status in (_c_call(c_library, spec, p, *args),
                                _numpy_call(linear_model, name, p, *args)):
                assert status == OK, (name, length, mass)
                assert _error(name, p, out, exact.reshape(-1)) <= BOUND, name


def test_no_kernel_warns_or_raises_on_hostile_states(linear_model, warnings_are_errors):
    """NaN, infinities, 1e308 and unreachable states: every kernel returns NaN with a
    non-OK status, without a floating-point warning (the NumPy contract)."""
    p = LINEAR_ROBOTS[1][1]
    hostile = np.array([[np.nan, 0.0, 0.0], [np.inf, 0.0, 0.0], [1e308, -1e308, 1e308],
                        [5.0, 0.0, 0.0], [0.0, 0.0, -np.inf]])
    for name in _specs():
        args = [hostile] * len(_arguments(linear_model, name))
        out, status = getattr(linear_model, name + "_with_status")(p, *args)
        flat = outputs_side_by_side(out, status)
        assert np.all(status != OK), name
        assert np.all(np.isnan(flat)), name
    bad_p = (np.nan,) + tuple(p[1:])
    out, status = linear_model.fk_with_status(bad_p, np.zeros(3))
    assert status == BAD_INPUT and np.all(np.isnan(out))
