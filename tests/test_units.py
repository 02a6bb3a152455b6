"""Results do not depend on the unit of length, anywhere inside the kernels' range.

The same robot in a length unit s times smaller: every length times s, g times
s, i_motor times s^2 (masses and angles unchanged).  Then x scales as s, J as
s, J^-1 as 1/s, J-dot q-dot as s, M, c, C, g and tau as s^2, q-ddot as 1;
every status stays what it was.  The kernels' range (deltagen.description.params.
SCALE_LIMITS, double: lengths 1e-15 .. 1e15 m, masses, inertia and g up to
1e15, each 0 or at least params.NONZERO_MINIMUM) is where this holds for every kernel, the derivative kernels included;
outside it the parameters are refused.
"""

import inspect
import itertools

import numpy as np
import pytest

from conftest import ROBOT_BY_NAME, outputs_side_by_side, sample_states
from deltagen.description.params import NONZERO_MINIMUM, SCALE_LIMITS

BASE = ROBOT_BY_NAME["autonox_rl5"]
OK, BAD_INPUT = 0, 3
#: How each kernel's output scales with s (the kernels of the C contract).
SCALE_POWERS = {"ik": 0, "fk": 1, "jacobian": 1, "jacobian_inverse": -1, "jdot_qdot": 1,
                "mass_matrix": 2, "coriolis": 2, "coriolis_matrix": 2, "gravity": 2,
                "inverse_dynamics": 2, "forward_dynamics": 0}
INPUT_POWERS = {"x": 1, "tau": 2}   # q, q-dot, q-ddot are angles: unscaled
SMALL, BIG = SCALE_LIMITS["double"]


def in_length_unit(p, s):
    v = np.array(p, dtype=float)
    v[:4] *= s
    v[9] *= s * s      # i_motor, kg m^2
    v[11] *= s         # g, m/s^2
    return tuple(v)


def arguments(module, name, states, s=1.0):
    """The state arguments of kernel ``name`` (by its signature), scaled for unit s."""
    names = list(inspect.signature(getattr(module, name + "_with_status")).parameters)[1:]
    return [states[n] * s ** INPUT_POWERS.get(n, 0) for n in names]


def states_of(module, p):
    q, x, qd, qdd = sample_states(module, p, 20, 17)
    return {"q": q, "x": x, "qd": qd, "qdd": qdd, "tau": module.inverse_dynamics(p, q, qd, qdd)}


def kernel_names(module):
    return sorted(n[:-len("_with_status")] for n in dir(module) if n.endswith("_with_status"))


@pytest.mark.parametrize("s", [1e-14, 1e-3, 1e3, 3e7])   # i_motor s^2 <= 1e15 at 3e7
def test_results_do_not_depend_on_the_length_unit(both_models, s):
    """Every kernel of both models: the same statuses (all OK on sampled states),
    finite outputs; the contract's kernels scaled by s^k to 1e-12."""
    mod, ps = both_models.module, in_length_unit(BASE, s)
    st = states_of(mod, BASE)
    for name in kernel_names(mod):
        fn = getattr(mod, name + "_with_status")
        want, st0 = fn(BASE, *arguments(mod, name, st))
        got, st1 = fn(ps, *arguments(mod, name, st, s))
        want, got = outputs_side_by_side(want, st0), outputs_side_by_side(got, st1)
        assert np.all(st0 == OK) and np.all(st1 == OK), f"{name}, s = {s:g}: {np.unique(st1)}"
        assert np.all(np.isfinite(got)), f"{name}, s = {s:g}"
        if name in SCALE_POWERS:
            want = want * s ** SCALE_POWERS[name]
            err = np.max(np.abs(got - want)) / np.max(np.abs(want))
            assert err < 1e-12, f"{both_models.kind} {name}, s = {s:g}: off by {err:.1e}"


def test_corners_of_the_range_are_ok(both_models):
    """Lengths at either end, masses, i_motor and g at either end, in every
    combination: every kernel still OK and finite on the sampled states."""
    mod, p = both_models.module, np.array(BASE)
    st = states_of(mod, BASE)
    ends = [1.0001 * SMALL / min(p[:4]), 0.9999 * BIG / max(p[:4])]
    least = NONZERO_MINIMUM["double"]
    masses = p[4:9][p[4:9] > 0]
    for sl, sm, si, g in itertools.product(ends,
                                           [1.0001 * least["mass"] / min(masses),
                                            0.999 * BIG / max(p[4:9])],
                                           [least["inertia"], 0.999 * BIG],
                                           [least["g"], 0.999 * BIG]):
        ps = p.copy()
        ps[:4] *= sl
        ps[4:9] *= sm
        ps[9], ps[11] = si, g
        ps = tuple(ps)
        corner = dict(st, x=st["x"] * sl, tau=mod.inverse_dynamics(ps, st["q"], st["qd"], st["qdd"]))
        for name in kernel_names(mod):
            out, status = getattr(mod, name + "_with_status")(ps, *arguments(mod, name, corner))
            what = (f"{both_models.kind} {name} at lengths x{sl:.1e}, masses x{sm:.0e}, "
                    f"i_motor {si:.0e}, g {g:.0e}")
            assert np.all(status == OK) and np.all(np.isfinite(outputs_side_by_side(out, status))), what


@pytest.mark.parametrize("s", [1e-17, 1e17])
def test_outside_the_range_the_parameters_are_refused(impl, model, s):
    """Lengths below 1e-15 m or above 1e15 m: BAD_INPUT and NaN, in C and NumPy
    (at 1e-70 fk once returned a plate position off by half with OK)."""
    q = sample_states(model, BASE, 4, 3)[0][0]
    out, status = impl.fk(in_length_unit(BASE, s), q)
    assert status == BAD_INPUT and np.all(np.isnan(out)), (s, status, out)
