"""The four-axis Delta's C kernels (generated/c/delta4_model.h) against its NumPy module,
its batch forms, and the statuses of both: the shaft's refusals, psi, the parameter rules.
"""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from conftest import (DELTA4_KERNELS, FOUR_AXIS_ROBOTS, Delta4Params, massless_shaft,
                      sample_states4)

N = 12
SEED = 4242
OK, UNREACHABLE, SINGULAR, BAD_INPUT = 0, 1, 2, 3


def _inputs(name, q, x, qd, qdd, tau):
    """The state arguments of kernel ``name`` for state k."""
    table = {"ik": (x,), "fk": (q,), "jacobian": (q, x), "jacobian_inverse": (q, x),
             "singularity_measures": (q, x), "jdot_qdot": (q, x, qd),
             "mass_matrix": (q, x), "coriolis": (q, x, qd), "coriolis_matrix": (q, x, qd),
             "gravity": (q, x), "inverse_dynamics": (q, qd, qdd),
             "forward_dynamics": (q, qd, tau), "forearm_force": (q, qd, qdd),
             "control_terms": (q, qd), "inverse_dynamics_derivatives": (q, qd, qdd),
             "forward_dynamics_derivatives": (q, qd, tau)}
    return table[name]


def _flat(out):
    parts = out if isinstance(out, tuple) else (out,)
    return np.concatenate([np.ravel(a) for a in parts])


@pytest.mark.parametrize("kernel", list(DELTA4_KERNELS))
def test_c_gives_the_numpy_results(model4, cmodel4, kernel):
    worst = 0.0
    for name, p4 in FOUR_AXIS_ROBOTS:
        q, x, qd, qdd = sample_states4(p4, N, SEED)
        tau = model4.inverse_dynamics(p4, q, qd, qdd)
        args = _inputs(kernel, q, x, qd, qdd, tau)
        out_np, status_np = getattr(model4, kernel + "_with_status")(p4, *args)
        assert np.all(status_np == OK), (name, kernel, status_np)
        for k in range(N):
            out_c, status_c = getattr(cmodel4, kernel)(p4, *(a[k] for a in args))
            assert status_c == OK, (name, kernel, k, status_c)
            want = _flat(tuple(o[k] for o in out_np) if isinstance(out_np, tuple) else out_np[k])
            got = _flat(out_c)
            worst = max(worst, float(np.linalg.norm(got - want) / np.linalg.norm(want)))
    assert worst < 1e-13, f"{kernel}: C and NumPy differ by {worst:.2e}"


def test_batch_forms_give_the_single_calls(cmodel4):
    lib = cmodel4.lib
    name, p4 = FOUR_AXIS_ROBOTS[0]
    q, x, qd, _ = sample_states4(p4, N, SEED)
    dbl = ctypes.POINTER(ctypes.c_double)
    params = Delta4Params(*p4)
    for kernel, args, size in (("mass_matrix", (q, x), 16), ("fk", (q,), 4),
                               ("coriolis", (q, x, qd), 4)):
        fn = getattr(lib, f"delta4_{kernel}_batch")
        fn.restype = ctypes.c_int
        ins = [np.ascontiguousarray(a) for a in args]
        out = np.full(N * size, 12345.0)
        status = fn(ctypes.byref(params), ctypes.c_size_t(N),
                    *[a.ctypes.data_as(dbl) for a in ins], out.ctypes.data_as(dbl))
        assert status == OK
        single = np.array([np.ravel(getattr(cmodel4, kernel)(p4, *(a[k] for a in args))[0])
                           for k in range(N)])
        assert np.array_equal(out.reshape(N, size), single), kernel


def _impls(model4, cmodel4):
    def numpy_call(kernel, p4, *states):
        out, status = getattr(model4, kernel + "_with_status")(p4, *states)
        return out, int(status)
    return (("numpy", numpy_call),
            ("c", lambda kernel, p4, *states: getattr(cmodel4, kernel)(p4, *states)))


def _shaft_through_plate():
    """(p4, q, x) with the shaft's base joint exactly at the plate: h_shaft = z of fk(q)
    for q = (0.6, 0.6, 0.6) (X on the axis), so |X - B_s| = 0."""
    name, p4 = FOUR_AXIS_ROBOTS[0]
    q = np.array([0.6, 0.6, 0.6, 0.0])
    return p4, q


def test_shaft_at_the_plate_is_singular(model4, cmodel4):
    p4, q = _shaft_through_plate()
    x = model4.fk(p4, q)
    assert np.allclose(x[:2], 0.0, atol=1e-15)
    p_sing = list(p4)
    p_sing[18] = float(x[2])
    for label, call in _impls(model4, cmodel4):
        for kernel, args in (("mass_matrix", (q, x)), ("coriolis", (q, x, np.ones(4))),
                             ("gravity", (q, x)), ("inverse_dynamics", (q, np.ones(4), np.ones(4))),
                             ("forward_dynamics", (q, np.ones(4), np.ones(4))),
                             ("control_terms", (q, np.ones(4)))):
            out, status = call(kernel, p_sing, *args)
            assert status == SINGULAR, (label, kernel, status)
            parts = out if isinstance(out, tuple) else (out,)
            assert all(np.all(np.isnan(a)) for a in parts), (label, kernel)
        # the kinematics do not use the shaft's direction; mu_shaft reports 0
        mu, status = call("singularity_measures", p_sing, q, x)
        assert status == OK and mu[3] == 0.0, (label, mu)
        # just outside the threshold (|X - B_s| = 2e-6 l_b) the dynamics are OK again
        p_near = list(p_sing)
        p_near[18] = float(x[2]) + 2e-6 * p4[3]
        out, status = call("mass_matrix", p_near, q, x)
        assert status == OK and np.all(np.isfinite(out)), (label, status)


def test_shaft_too_short_is_unreachable(model4, cmodel4):
    name, p4 = FOUR_AXIS_ROBOTS[0]
    q, x, qd, qdd = (a[0] for a in sample_states4(p4, 1, SEED))
    dist = float(np.linalg.norm(x[:3] - np.array([0.0, 0.0, p4[18]])))
    short = list(p4)
    short[15] = short[17] = 0.49 * dist
    fits = list(p4)
    fits[15] = fits[17] = 0.51 * dist
    for label, call in _impls(model4, cmodel4):
        for kernel, args in (("ik", (x,)), ("fk", (q,)), ("jacobian", (q, x)),
                             ("mass_matrix", (q, x)), ("inverse_dynamics", (q, qd, qdd))):
            assert call(kernel, short, *args)[1] == UNREACHABLE, (label, kernel)
            assert call(kernel, fits, *args)[1] == OK, (label, kernel)


def test_psi_must_go_with_q(model4, cmodel4):
    name, p4 = FOUR_AXIS_ROBOTS[2]
    q, x, qd, _ = (a[0] for a in sample_states4(p4, 1, SEED))
    off = x.copy()
    off[3] += 1e-3
    for label, call in _impls(model4, cmodel4):
        for kernel, args in (("jacobian", (q, off)), ("mass_matrix", (q, off)),
                             ("coriolis", (q, off, qd))):
            assert call(kernel, p4, *args)[1] == BAD_INPUT, (label, kernel)
        near = x.copy()
        near[3] += 1e-7
        assert call("jacobian", p4, q, near)[1] == OK, label


@pytest.mark.parametrize("field,value", [(12, 0.0), (15, 0.0), (17, -1.0), (14, -1e-3),
                                         (18, float("nan")), (13, float("inf"))])
def test_parameter_rules(model4, cmodel4, field, value):
    """i_motor4 = i_tool = 0 (with field 12 zero and i_tool set zero too), a zero or
    negative tube length, a negative tube mass, NaN or Inf are BAD_INPUT."""
    name, p4 = FOUR_AXIS_ROBOTS[0]
    q, x, _, _ = (a[0] for a in sample_states4(p4, 1, SEED))
    bad = list(p4)
    bad[field] = value
    if field == 12:
        bad[13] = 0.0
    for label, call in _impls(model4, cmodel4):
        out, status = call("mass_matrix", bad, q, x)
        assert status == BAD_INPUT and np.all(np.isnan(out)), (label, field, status)
    assert model4.mass_matrix_with_status(massless_shaft(p4, 1.0), q, x)[1] == OK
