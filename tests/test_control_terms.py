"""The fused control tick ``control_terms``: (x, J, M, c, g) from one call equal
what fk, jacobian, mass_matrix, coriolis and gravity give for the same state,
in C and NumPy, for both models; the status is the first failing one of the
separate kernels (inverse_dynamics for the checks on fk's x, then mass_matrix);
the batch form equals the scalar one."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

from conftest import (PURE_TYPE2_ROBOT, ROBOT_BY_NAME, ROBOTS, DeltaParams, no_assembly_q,
                      sample_states)

PTR = ctypes.POINTER(ctypes.c_double)
NAMES = ("x", "J", "M", "c", "g")
SIZES = (3, 9, 9, 3, 3)
SHAPES = ((3,), (3, 3), (3, 3), (3,), (3,))
#: separate kernel and the states it takes, for each output of control_terms
SEPARATE = (("fk", ("q",)), ("jacobian", ("q", "x")), ("mass_matrix", ("q", "x")),
            ("coriolis", ("q", "x", "qd")), ("gravity", ("q", "x")))
#: fused against separate: the same expressions, CSE may reorder a few of them
REL_TOL = 1e-14


def _ptr(a):
    return ctypes.cast(a.ctypes.data, PTR) if a is not None else None


def c_fused(lib, prefix, p, q, qd, outs=None):
    """PREFIX_control_terms on one state: ((x, J, M, c, g) as flat arrays, status)."""
    fn = getattr(lib, f"{prefix}_control_terms")
    fn.restype = ctypes.c_int
    outs = outs if outs is not None else [np.full(n, 12345.0) for n in SIZES]
    args = [np.ascontiguousarray(v, dtype=float) for v in (q, qd)]
    status = fn(ctypes.byref(DeltaParams(*map(float, p))), *map(_ptr, args), *map(_ptr, outs))
    return outs, int(status)


def c_separate(lib, prefix, name, p, *states):
    """PREFIX_NAME on one state: (flat output, status)."""
    fn = getattr(lib, f"{prefix}_{name}")
    fn.restype = ctypes.c_int
    out = np.full(9 if name in ("jacobian", "mass_matrix") else 3, 12345.0)
    args = [np.ascontiguousarray(s, dtype=float) for s in states]
    status = fn(ctypes.byref(DeltaParams(*map(float, p))), *map(_ptr, args), _ptr(out))
    return out, int(status)


def c_fused_batch(lib, prefix, p, q, qd, outs=None):
    """PREFIX_control_terms_batch on n states: (outputs (n, size) each, worst status)."""
    fn = getattr(lib, f"{prefix}_control_terms_batch")
    fn.restype = ctypes.c_int
    n = len(q)
    outs = outs if outs is not None else [np.full((n, s), 12345.0) for s in SIZES]
    status = fn(ctypes.byref(DeltaParams(*map(float, p))), ctypes.c_size_t(n),
                _ptr(q), _ptr(qd), *map(_ptr, outs))
    return outs, int(status)


def _assert_close(fused, separate, what):
    """Per state and output: max |fused - separate| <= REL_TOL max |separate|."""
    for name, a, b in zip(NAMES, fused, separate):
        a = np.asarray(a).reshape(len(b), -1)
        b = np.asarray(b).reshape(len(b), -1)
        scale = np.abs(b).max(axis=1)
        err = np.abs(a - b).max(axis=1)
        worst = float(np.max(err / scale))
        assert worst <= REL_TOL, f"{what}: {name} differs by {worst:.2e} relative"


def test_numpy_fused_equals_separate_kernels(both_models, robot):
    mod = both_models.module
    _, p = robot
    q, x, qd, _ = sample_states(mod, p, 100, 31)
    fused, status = mod.control_terms_with_status(p, q, qd)
    assert np.all(status == mod.OK)
    pool = dict(q=q, x=x, qd=qd)
    separate = [getattr(mod, name)(p, *[pool[s] for s in ins]) for name, ins in SEPARATE]
    _assert_close(fused, separate, f"NumPy {both_models.kind} {robot[0]}")


def test_c_fused_equals_separate_kernels(c_library, both_models):
    prefix, mod = both_models.prefix, both_models.module
    for name, p in ROBOTS:
        q, _, qd, _ = sample_states(mod, p, 25, 32)
        fused, separate = [[] for _ in NAMES], [[] for _ in NAMES]
        for qi, qdi in zip(q, qd):
            outs, status = c_fused(c_library, prefix, p, qi, qdi)
            assert status == 0, (name, qi)
            x, st = c_separate(c_library, prefix, "fk", p, qi)
            assert st == 0
            pool = dict(q=qi, x=x, qd=qdi)
            for k, (kernel, ins) in enumerate(SEPARATE):
                out, st = c_separate(c_library, prefix, kernel, p, *[pool[s] for s in ins])
                assert st == 0, (kernel, name)
                fused[k].append(outs[k])
                separate[k].append(out)
        _assert_close(fused, separate, f"C {prefix} {name}")


def test_numpy_broadcasts_over_leading_axes(both_models):
    mod = both_models.module
    p = ROBOT_BY_NAME["autonox_rl5"]
    q, _, qd, _ = sample_states(mod, p, 10, 33)
    q3 = np.stack([q, q[::-1]])                      # (2, 10, 3) against qd (10, 3)
    (x, J, M, c, g), status = mod.control_terms_with_status(p, q3, qd)
    assert [a.shape for a in (x, J, M, c, g)] == [(2, 10) + s for s in SHAPES]
    assert status.shape == (2, 10)
    np.testing.assert_array_equal(M[1], mod.mass_matrix(p, q[::-1], mod.fk(p, q[::-1])))
    np.testing.assert_array_equal(c[1], mod.control_terms(p, q[::-1], qd)[3])
    one = mod.control_terms(p, q[0], qd[0])
    assert [a.shape for a in one] == list(SHAPES)


def _hard_states(mod, p):
    """(q, qd) rows near and at every check of the fused kernel: the type-2
    measure straddling tol_parallel_fk (1e-4) and tol_singular (1e-6), fk's fold
    and no-assembly states, and non-finite inputs."""
    rows = []
    for off in (3e-2, 1e-3, 2e-4, 5e-5, 1e-5, 1e-6, 1e-7, 0.0, -1e-4):
        rows.append(np.full(3, 0.5 + off))     # PURE_TYPE2_ROBOT is singular at 0.5
    _, q_bad = no_assembly_q()
    rows += [q_bad, np.array([np.nan, 0.1, 0.2]), np.array([0.1, np.inf, 0.2])]
    q, _, _, _ = sample_states(mod, ROBOT_BY_NAME["autonox_rl5"], 4, 34)
    rows += list(q)
    qd = np.tile([0.3, -0.2, 0.1], (len(rows), 1))
    qd[-1] = [0.0, np.nan, 0.0]                 # a finite q with a bad qd
    return np.array(rows), qd


def _expected_status(status_id, status_mm):
    """The union of the separate kernels' checks, in the fused kernel's order."""
    return np.where(status_id != 0, status_id, status_mm)


@pytest.mark.parametrize("p", [PURE_TYPE2_ROBOT, ROBOT_BY_NAME["autonox_rl5"],
                               (0.2, 0.05, -0.2) + PURE_TYPE2_ROBOT[3:]],
                         ids=["type2", "rl5", "negative_l_a"])
def test_statuses_agree_with_the_separate_kernels(c_library, both_models, p):
    prefix, mod = both_models.prefix, both_models.module
    q, qd = _hard_states(mod, p)
    fused, status = mod.control_terms_with_status(p, q, qd)
    _, s_id = mod.inverse_dynamics_with_status(p, q, qd, np.zeros_like(q))
    x = mod.fk(p, q)
    _, s_mm = mod.mass_matrix_with_status(p, q, np.where(np.isfinite(x), x, 0.0))
    expected = _expected_status(s_id, s_mm)
    np.testing.assert_array_equal(status, expected)
    if p is PURE_TYPE2_ROBOT:   # the family reaches OK, SINGULAR and BAD_INPUT
        assert {0, 2, 3} <= set(status.tolist())
    for a in fused:
        bad = status != 0
        assert np.isnan(a[bad]).all() and np.isfinite(a[~bad]).all()
    for k in range(len(q)):
        outs, st = c_fused(c_library, prefix, p, q[k], qd[k])
        assert st == expected[k], (k, q[k], st, expected[k])
        for a in outs:
            assert np.isnan(a).all() if st else np.isfinite(a).all()


def test_c_null_and_overlapping_outputs_are_bad_input(c_library):
    p = ROBOT_BY_NAME["autonox_rl5"]
    q, qd = np.full(3, 0.3), np.zeros(3)
    outs = [np.full(n, 1.0) for n in SIZES]
    outs[2] = None                                   # M == NULL
    got, status = c_fused(c_library, "delta", p, q, qd, outs)
    assert status == 3
    assert all(np.isnan(a).all() for a in got if a is not None)
    shared = np.full(11, 1.0)                        # x overlaps J
    views = [shared[:3], shared[2:11], np.zeros(9), np.zeros(3), np.zeros(3)]
    got, status = c_fused(c_library, "delta", p, q, qd, views)
    assert status == 3 and np.isnan(shared).all() and np.isnan(views[2]).all()
    assert c_fused(c_library, "delta", p, q, qd)[1] == 0   # the same state, own arrays


def test_c_batch_equals_scalar(c_library, both_models):
    prefix, mod = both_models.prefix, both_models.module
    p = ROBOT_BY_NAME["irb360_like"]
    q, _, qd, _ = sample_states(mod, p, 12, 35)
    q = np.array(q)
    q[5] = [np.nan, 0.0, 0.0]                        # one bad state in the middle
    outs, status = c_fused_batch(c_library, prefix, p, q, np.array(qd))
    assert status == 3
    for k in range(len(q)):
        scalar, st = c_fused(c_library, prefix, p, q[k], qd[k])
        assert st == (3 if k == 5 else 0)
        for a, b in zip(outs, scalar):
            np.testing.assert_array_equal(a[k], b)   # bit for bit, NaN included
    # in place: x written over q (same size per state) is allowed
    q_ok = np.array(sample_states(mod, p, 12, 35)[0])
    in_place = [q_ok] + [np.zeros((12, s)) for s in SIZES[1:]]
    fresh, _ = c_fused_batch(c_library, prefix, p, q_ok.copy(), np.array(qd))
    got, status = c_fused_batch(c_library, prefix, p, q_ok, np.array(qd), in_place)
    assert status == 0
    for a, b in zip(got, fresh):
        np.testing.assert_array_equal(a, b)
    # M over J: refused, every output NaN
    shared = np.zeros(12 * 9 + 50)
    overl = [np.zeros((12, 3)), shared[:108].reshape(12, 9), shared[50:].reshape(12, 9),
             np.zeros((12, 3)), np.zeros((12, 3))]
    outs, status = c_fused_batch(c_library, prefix, p, q_ok.copy(), np.array(qd), overl)
    assert status == 3 and np.isnan(shared).all()
    assert all(np.isnan(a).all() for a in overl)


def test_package_wrapper_returns_the_tuple_and_names_a_failed_state():
    from deltagen.api import Delta, UnreachableError
    from deltagen.description.params import RobotParams

    p = ROBOT_BY_NAME["autonox_rl5"]
    robot = Delta(RobotParams(*p))
    q = np.array([[0.3, 0.2, 0.1], no_assembly_q()[1]])
    x, J, M, c, g = robot.control_terms(q[:1], np.zeros((1, 3)))
    assert J.shape == (1, 3, 3) and np.allclose(M[0], M[0].T)
    with pytest.raises(UnreachableError, match=r"control_terms at index \(1,\)"):
        robot.control_terms(q, np.zeros((2, 3)))
