"""What the emitted NumPy kernels accept, refuse and never do.

* No floating-point warning for any input (warnings are errors here, with
  numpy's error state at "warn" for every kind, underflow included): infinite,
  NaN, huge (1.7e308), tiny (1e-308, subnormal 1e-320), zero and negative parameters,
  alone and in pairs, and such values in every component of every state
  argument.  Where a result is not valid the output is NaN and the status is
  not OK; a non-finite input is BAD_INPUT.
* Complex, object, boolean and string arrays are refused (p entries and every
  state argument) with a TypeError naming the argument and the dtype; a
  complex value is never silently truncated to its real part.
* p is a sequence in PARAMS order or has ``as_tuple()`` (RobotParams); a
  mapping, a set and other non-sequences are refused by name.
"""

from __future__ import annotations

import dataclasses
import inspect
import itertools
from fractions import Fraction

import numpy as np
import pytest

from conftest import ROBOT_BY_NAME, outputs_side_by_side, sample_states
from deltagen.description.params import load_preset

OK, BAD_INPUT = 0, 3
BASE = ROBOT_BY_NAME["autonox_rl5"]
RL5 = load_preset("autonox_rl5")
ADVERSARIAL = (np.inf, -np.inf, np.nan, 1.7e308, -1.7e308, 1e-308, 1e-320, 0.0, -1.0, 1e154)


pytestmark = pytest.mark.usefixtures("warnings_are_errors")


def kernels(module):
    """(name, state argument names) of every ``*_with_status`` kernel of the module."""
    found = []
    for name, fn in inspect.getmembers(module, inspect.isfunction):
        if name.endswith("_with_status"):
            found.append((name.removesuffix("_with_status"),
                          list(inspect.signature(fn).parameters)[1:]))
    assert len(found) >= 11, f"only {len(found)} kernels found"
    return found


def valid_states(module, args, n=1):
    """One valid value (n, 3) per state argument name, from the seeded sampler."""
    q, x, qd, qdd = (np.array(a) for a in sample_states(module, BASE, n, 11))
    return {"q": q, "x": x, "qd": qd, "qdd": qdd, "tau": 5.0 * qdd}


def call(module, name, p, states):
    """(every output entry, flattened per state; status).  A fused kernel
    (control_terms) returns a tuple of outputs: they are laid side by side."""
    out, status = getattr(module, f"{name}_with_status")(p, *states)
    return outputs_side_by_side(out, status), np.asarray(status)


def assert_nan_exactly_where_not_ok(name, out, status):
    lead = status.shape
    flat = out.reshape(lead + (-1,))
    bad = status != OK
    assert np.isnan(flat[bad]).all(), f"{name}: a non-OK status with a number"
    assert np.isfinite(flat[~bad]).all(), f"{name}: OK with a non-finite entry"


# ------------------------------------------------------------------ no warnings
def adversarial_parameter_batch():
    """(12 arrays (N,), N): the RL5 with each parameter, and each pair of
    parameters, set to every combination of ADVERSARIAL values."""
    rows = []
    for k in range(12):
        for a in ADVERSARIAL:
            p = list(BASE)
            p[k] = a
            rows.append(p)
    for i, j in itertools.combinations(range(12), 2):
        for a, b in itertools.product(ADVERSARIAL, repeat=2):
            p = list(BASE)
            p[i], p[j] = a, b
            rows.append(p)
    arr = np.array(rows)
    return tuple(arr[:, k] for k in range(12)), arr


def test_adversarial_parameters_never_warn_and_give_nan_with_bad_input(both_models):
    """Every kernel on ~6 700 parameter vectors at once (parameters broadcast
    over the batch): no warning, NaN exactly where not OK, and BAD_INPUT
    wherever a parameter is not finite or the loops cannot close."""
    p, rows = adversarial_parameter_batch()
    with np.errstate(all="ignore"):
        closing = rows[:, 2] + rows[:, 3] > np.abs(rows[:, 0] - rows[:, 1])
    must_fail = ~np.isfinite(rows).all(axis=1) | ~closing
    for name, args in kernels(both_models.module):
        one = valid_states(both_models.module, args)
        out, status = call(both_models.module, name, p, [one[a][0] for a in args])
        assert status.shape == (rows.shape[0],), name
        assert_nan_exactly_where_not_ok(name, out, status)
        assert (status[must_fail] == BAD_INPUT).all(), name


@pytest.mark.parametrize("k, value", [(2, 1.7e308), (0, np.inf), (3, -np.inf)])
def test_adversarial_scalar_parameter_pairs_never_warn(both_models, k, value):
    """The reported cases, with plain floats: l_a = l_b = 1.7e308 overflowed
    l_a + l_b, r_a = r_b = inf made inf - inf, l_a = inf, l_b = -inf likewise."""
    pair = {2: 3, 0: 1, 3: 2}[k]
    p = list(BASE)
    p[k] = value
    p[pair] = value if k != 3 else np.inf
    for name, args in kernels(both_models.module):
        one = valid_states(both_models.module, args)
        out, status = call(both_models.module, name, p, [one[a][0] for a in args])
        assert int(status) == BAD_INPUT, f"{name}: status {int(status)}"
        assert np.isnan(out).all(), name


def test_adversarial_states_never_warn_and_give_nan(both_models):
    """Every component of every state argument over the ADVERSARIAL values
    (10^3 rows per argument, the others valid): no warning, NaN exactly where
    not OK, BAD_INPUT wherever an input is not finite."""
    grid = np.array(list(itertools.product(ADVERSARIAL, repeat=3)))
    for name, args in kernels(both_models.module):
        one = valid_states(both_models.module, args)
        for k, arg in enumerate(args):
            states = [np.broadcast_to(one[a][0], grid.shape) for a in args]
            states[k] = grid
            out, status = call(both_models.module, name, BASE, states)
            assert_nan_exactly_where_not_ok(f"{name}({arg})", out, status)
            nonfinite = ~np.isfinite(grid).all(axis=1)
            assert (status[nonfinite] == BAD_INPUT).all(), f"{name}({arg})"


def test_python_layer_never_warns_on_a_huge_target():
    """ik of a target at 1.7e308 m: UnreachableError (the reach gap overflowed
    in numpy.hypot with a RuntimeWarning)."""
    from deltagen.api import Delta, UnreachableError

    robot = Delta(RL5)
    with pytest.raises(UnreachableError, match=r"ik: plate position out of reach of arm \d by "
                                               r"more than a float holds"):
        robot.ik([1.7e308, -1.7e308, 1.7e308])
    with pytest.raises(UnreachableError, match=r"out of reach of arm \d by 1e\+200 m"):
        robot.ik([1e200, 0.0, 0.0])


# ------------------------------------------------------------------ dtypes
REFUSED = [
    (np.array([0.3, 0.2, 0.4]) + 1e-9j, r"complex128: complex values are refused, not truncated"),
    ([0.3 + 0j, 0.2, 0.4], r"complex128"),
    (np.array([0.3, 0.2, 0.4], dtype=object), r"object: convert to float first"),
    ([Fraction(3, 10), 0.2, 0.4], r"object"),
    ([10 ** 400, 0.0, 0.0], r"object"),
    (np.array([True, False, True]), r"bool"),
    (["0.3", "0.2", "0.4"], r"<U3"),
]


@pytest.mark.parametrize("value, dtype", REFUSED)
def test_non_real_state_arguments_are_refused_by_name_and_dtype(both_models, value, dtype):
    for name, args in kernels(both_models.module):
        one = valid_states(both_models.module, args)
        for k, arg in enumerate(args):
            states = [one[a][0] for a in args]
            states[k] = value
            with pytest.raises(TypeError, match=rf"^{arg} has dtype {dtype}"):
                call(both_models.module, name, BASE, states)


@pytest.mark.parametrize("value, dtype", [
    (0.42 + 0j, r"complex128: complex values are refused"),
    (np.complex64(0.42), r"complex64"),
    (np.array([0.42, 0.43], dtype=object), r"object"),
    (Fraction(21, 50), r"object"),
    (True, r"bool"),
    ("0.42", r"<U4"),
])
def test_non_real_parameters_are_refused_by_index_name_and_dtype(model, value, dtype):
    p = list(BASE)
    p[2] = value
    q = valid_states(model, ["q"])["q"][0]
    with pytest.raises(TypeError, match=rf"^p\[2\] \(l_a\) has dtype {dtype}"):
        model.fk(p, q)


def test_the_python_layer_refuses_complex_states_by_name():
    from deltagen.api import Delta

    robot = Delta(RL5)
    with pytest.raises(TypeError, match=r"^x has dtype complex128"):
        robot.ik([0.0, 0.0, -0.9 + 0.1j])
    with pytest.raises(TypeError, match=r"^qd has dtype complex128"):
        robot.inverse_dynamics([0.3, 0.2, 0.4], [1j, 0.0, 0.0], [0.0, 0.0, 0.0])


def test_complex_input_is_not_truncated_to_its_real_part(model):
    """The defect: q + 1e-3j gave the result of q (ComplexWarning at most)."""
    q = valid_states(model, ["q"])["q"][0]
    with pytest.raises(TypeError, match="complex"):
        model.fk(BASE, q + 1e-3j)


def test_integer_and_single_precision_inputs_are_real_numbers(model):
    """Integer and float32 dtypes are real numbers: same result as float64."""
    q = np.array([0, 1, 0])
    np.testing.assert_array_equal(model.fk(BASE, q), model.fk(BASE, q.astype(float)))
    q32 = np.array([0.25, 0.5, 0.125], dtype=np.float32)
    np.testing.assert_array_equal(model.fk(BASE, q32), model.fk(BASE, q32.astype(float)))
    p = list(BASE)
    p[5] = np.int64(0)
    np.testing.assert_array_equal(model.fk(p, q), model.fk(BASE, q))


# ------------------------------------------------------------------ the form of p
def test_robot_params_are_accepted_wherever_a_sequence_is(both_models):
    """RobotParams through its as_tuple(): bit-identical to the tuple."""
    for name, args in kernels(both_models.module):
        states = [v[0] for v in (valid_states(both_models.module, args)[a] for a in args)]
        by_tuple = call(both_models.module, name, RL5.as_tuple(), states)
        by_object = call(both_models.module, name, RL5, states)
        np.testing.assert_array_equal(by_object[0], by_tuple[0], err_msg=name)
        np.testing.assert_array_equal(by_object[1], by_tuple[1], err_msg=name)


def test_a_dict_is_refused_with_how_to_pass_it(model):
    q = valid_states(model, ["q"])["q"][0]
    as_dict = dict(zip(model.PARAMS, BASE))
    with pytest.raises(TypeError, match=r"^p is a dict: a mapping's order need not be the order "
                                        r"of PARAMS; pass a list, tuple or array in the order of "
                                        r"PARAMS "
                                        r"\(r_a, r_b, .*, g\) or an object with as_tuple\(\), "
                                        r"such as \[p\[name\] for name in PARAMS\] or a "
                                        r"RobotParams"):
        model.fk(as_dict, q)
    np.testing.assert_array_equal(model.fk([as_dict[n] for n in model.PARAMS], q),
                                  model.fk(BASE, q))


@pytest.mark.parametrize("kind", [set, frozenset])
def test_a_set_is_refused_it_has_no_order(model, kind):
    """Twelve distinct floats in a set ran in hash order: a plausible wrong robot."""
    q = valid_states(model, ["q"])["q"][0]
    distinct = list(BASE)
    assert len(set(distinct)) == 12
    with pytest.raises(TypeError, match=rf"^p is a {kind.__name__}, which has no order; pass a "
                                        r"list, tuple or array in the order of PARAMS"):
        model.fk(kind(distinct), q)


def test_other_non_sequences_are_refused_by_type(model):
    q = valid_states(model, ["q"])["q"][0]

    @dataclasses.dataclass
    class Loose:
        r_a: float = 0.33

    for p, what in ((Loose(), "Loose"), (iter(BASE), "tuple_iterator"),
                    ("r_a r_b l_a l_b", "str"), (0.33, "float"), (range(12), "range"),
                    ({}.keys(), "dict_keys"), (np.array(0.33), "ndarray of shape \\(\\)")):
        with pytest.raises(TypeError, match=rf"^p is a {what}: pass a list, tuple or array in "
                                            r"the order of PARAMS"):
            model.fk(p, q)


def test_an_as_tuple_of_the_wrong_length_is_named(model):
    class Short:
        def as_tuple(self):
            return BASE[:10]

    with pytest.raises(ValueError, match=r"p has 10 entries, expected 12"):
        model.fk(Short(), np.zeros(3))
