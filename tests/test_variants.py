"""Batch kernels, the single-precision deltaf_ flavour and delta_singularity_measures."""

from __future__ import annotations

import ctypes

import numpy as np
import pytest

import float_truth as ft
import reference as ref
from conftest import (PURE_TYPE2_ROBOT, PURE_TYPE2_STATE, ROBOTS, sample_states,
                      type1_singular_state)

PTR = ctypes.c_void_p


INPUTS = ft.CORE_INPUTS


def batch(lib, prefix, name, p, states, dtype):
    """Call PREFIX_NAME_batch on n states; returns (out (n, size), status)."""
    arrays = [np.ascontiguousarray(s, dtype=dtype) for s in states]
    n = len(arrays[0])
    out = np.full((n, ft.SIZE.get(name, 3)), 12345.0, dtype=dtype)
    params = (ft.DoubleParams if dtype == np.float64 else ft.FloatParams)(*map(float, p))
    fn = getattr(lib, f"{prefix}_{name}_batch")
    fn.restype = ctypes.c_int
    status = fn(ctypes.byref(params), ctypes.c_size_t(n),
                *[PTR(a.ctypes.data) for a in arrays], PTR(out.ctypes.data))
    return out, status


def _states(model, p, names, n=60, seed=11):
    q, x, qd, qdd = sample_states(model, p, n, seed)
    tau = model.inverse_dynamics(p, q, qd, qdd)
    pool = dict(q=q, x=x, qd=qd, qdd=qdd, tau=tau)
    return [pool[k] for k in names]


@pytest.mark.parametrize("name", sorted(INPUTS))
def test_batch_equals_numpy_state_by_state(c_library, model, robot, name):
    _, p = robot
    states = _states(model, p, INPUTS[name])
    out, status = batch(c_library, "delta", name, p, states, np.float64)
    expected = getattr(model, name)(p, *states).reshape(len(out), -1)
    assert status == 0
    # Same expressions, same order of operations up to CSE: a few ulps of the scale.
    scale = np.abs(expected).max(axis=1, keepdims=True)
    assert np.max(np.abs(out - expected) / scale) < 1e-12


def test_batch_reports_the_worst_status_and_nans_only_the_failing_states(c_library, model):
    p = ROBOTS[0][1]
    q, _, _, _ = sample_states(model, p, 5, 3)
    x = np.array(model.fk(p, q))
    x[2] = [np.nan, 0.0, -1.0]          # BAD_INPUT
    x[3] = [0.0, 0.0, -50.0]            # UNREACHABLE
    out, status = batch(c_library, "delta", "ik", p, [x], np.float64)
    assert status == 3
    assert np.isnan(out[2]).all() and np.isnan(out[3]).all()
    np.testing.assert_allclose(out[[0, 1, 4]], q[[0, 1, 4]], atol=1e-12)


def test_batch_rejects_null_arrays_but_accepts_zero_states(c_library, model):
    """A NULL input array is BAD_INPUT and every one of the n outputs is NaN (not the
    caller's stale values); a NULL output is BAD_INPUT; n = 0 is OK whatever the pointers."""
    params = ft.DoubleParams(*ROBOTS[0][1])
    q, x, _, _ = sample_states(model, ROBOTS[0][1], 2, 5)
    fk, jac = c_library.delta_fk_batch, c_library.delta_jacobian_batch
    fk.restype = jac.restype = ctypes.c_int
    out = np.ones(6)
    assert fk(ctypes.byref(params), ctypes.c_size_t(2), None, PTR(out.ctypes.data)) == 3
    assert np.isnan(out).all(), out
    qa, xa, big = np.ascontiguousarray(q), np.ascontiguousarray(x), np.ones(18)
    for args in ((PTR(qa.ctypes.data), None), (None, PTR(xa.ctypes.data))):
        big[:] = 1.0
        assert jac(ctypes.byref(params), ctypes.c_size_t(2), *args, PTR(big.ctypes.data)) == 3
        assert np.isnan(big).all(), big
    assert fk(ctypes.byref(params), ctypes.c_size_t(1), PTR(qa.ctypes.data), None) == 3
    assert fk(ctypes.byref(params), ctypes.c_size_t(0), None, None) == 0


def _float_against_double(c_library, model, p, name, n):
    """Worst |deltaf_ - delta_| relative to each state's largest double output, on the
    sampled states with mu1 mu2^2 >= 2e-2 (twice the float kernels' round-off
    threshold, docs/accuracy-float.md: closer, float refuses by design; for gravity
    and inverse dynamics mu1 mu2^2 size / T >= 2e-2, their cancellation check's
    product): the float kernel gets float inputs and its x from deltaf_fk (as a
    float controller would).  Both must return OK on every such state."""
    q, x, qd, qdd = sample_states(model, p, n, 11)
    mu = model.singularity_measures(p, q, x)
    product = mu[:, 0] * mu[:, 1] ** 2
    if name in ("gravity", "inverse_dynamics"):
        product = product * ft.cancellation_ratio(c_library, p, q, qd, qdd)[name]
    far = product >= 2e-2
    assert far.sum() >= n // 4, (p, int(far.sum()))
    tau = model.inverse_dynamics(p, q, qd, qdd)
    pool = dict(q=q[far], x=x[far], qd=qd[far], qdd=qdd[far], tau=tau[far])
    states = [pool[k] for k in INPUTS[name]]
    ref_out, status_d = batch(c_library, "delta", name, p, states, np.float64)
    fstates = [np.asarray(s, dtype=np.float32) for s in states]
    if "x" in INPUTS[name] and name != "ik":
        fstates[INPUTS[name].index("x")], st = batch(c_library, "deltaf", "fk", p,
                                                      [fstates[0]], np.float32)
        assert st == 0, (p, "fk")
    out, status_f = batch(c_library, "deltaf", name, p, fstates, np.float32)
    assert status_d == 0 and status_f == 0, (p, name, status_d, status_f)
    return float(np.max(np.abs(out - ref_out) / np.abs(ref_out).max(axis=1, keepdims=True)))


@pytest.mark.parametrize("name", sorted(INPUTS))
def test_single_precision_error_is_bounded(c_library, model, name):
    """deltaf_ against delta_ over every canonical robot and sampled state.

    The float kernels get float inputs, and plate positions from deltaf_fk (as
    a float controller would).  Float round-off is 6e-8; the sampled states stay
    1e-3 away from both singularities, where the kernels amplify input error by
    at most ~1e3, so 1e-4 of each output's scale bounds what round-off can do.
    """
    worst = max(_float_against_double(c_library, model, p, name, 100) for _, p in ROBOTS)
    assert worst < 1e-4, worst


@pytest.mark.parametrize("s, mass", [(0.01, 1.0), (0.01, 250.0), (30.0, 1.0), (30.0, 250.0)])
def test_single_precision_near_the_ends_of_its_range(c_library, model, s, mass):
    """The float range is lengths 1e-3 .. 1e3 m, masses, inertia and g up to 1e3
    (deltagen.description.params.SCALE_LIMITS): the RL5 with its lengths scaled by s
    (4.2 mm arms at 0.01, 32 m forearms at 30; g and i_motor scaled with it) and
    its masses by ``mass`` (924 kg arms at 250), float against double: every
    kernel OK, within 1e-4 of each output's scale as on the canonical robots."""
    v = np.array(ROBOTS[0][1], dtype=float)
    v[:4] *= s
    v[4:9] *= mass
    v[9] *= s * s
    v[11] *= s
    p = tuple(v)
    for name in sorted(INPUTS):
        err = _float_against_double(c_library, model, p, name, 40)
        assert err < 1e-4, (name, s, mass, err)


def test_singularity_measures_match_the_reference(model, robot):
    _, p = robot
    q, x, _, _ = sample_states(model, p, 80, 5)
    mu = model.singularity_measures(p, q, x)
    np.testing.assert_allclose(mu[:, 0], ref.sing_type1(p, q, x), rtol=1e-10)
    np.testing.assert_allclose(mu[:, 1], ref.sing_type2(p, q, x), rtol=1e-10)
    jac = model.jacobian(p, q, x)
    np.testing.assert_allclose(mu[:, 2], 1.0 / np.linalg.cond(jac, "fro"), rtol=1e-9)


def test_singularity_measures_vanish_at_each_singularity(model):
    q, x = PURE_TYPE2_STATE
    mu, status = model.singularity_measures_with_status(PURE_TYPE2_ROBOT, q, x)
    assert status == 0
    assert mu[1] < 1e-12 and mu[2] < 1e-12 and mu[0] > 0.1
    p = ROBOTS[0][1]
    q, x = type1_singular_state(p)
    mu, status = model.singularity_measures_with_status(p, q, x)
    assert status == 0
    assert mu[0] < 1e-9 and mu[2] < 1e-9 and mu[1] > 1e-2


def test_dynamics_at_an_exactly_singular_q_are_never_ok(model, cmodel):
    """At the tangent assembly fk is only sqrt(eps) accurate; the kernels built on
    it must still refuse: no OK with a 1e26 N m torque."""
    q, _ = PURE_TYPE2_STATE
    qd = np.array([0.3, -0.2, 0.1])
    for impl in (model.inverse_dynamics_with_status, cmodel.inverse_dynamics,
                 model.forward_dynamics_with_status, cmodel.forward_dynamics):
        out, status = impl(PURE_TYPE2_ROBOT, q, qd, qd)
        assert int(status) in (1, 2) and np.isnan(out).all()
    x = model.fk(PURE_TYPE2_ROBOT, q)
    if np.isfinite(x).all():
        for name in ("jacobian", "mass_matrix", "gravity"):
            out, status = getattr(model, f"{name}_with_status")(PURE_TYPE2_ROBOT, q, x)
            assert int(status) == 2, name


def test_numpy_block_evaluation_is_exact_and_keeps_shapes(model):
    """Above 8192 states the NumPy kernels work in blocks: same numbers, same shapes."""
    p = ROBOTS[0][1]
    q, x, qd, qdd = sample_states(model, p, 50, 4)
    big_q = np.tile(q, (400, 1)).reshape(100, 200, 3)        # 20 000 states, 2 leading axes
    big_q[3, 7] = np.nan
    tau, status = model.inverse_dynamics_with_status(p, big_q, qd[0], qdd[0])
    assert tau.shape == (100, 200, 3) and status.shape == (100, 200)
    one_block = model.inverse_dynamics(p, q, qd[0], qdd[0])    # the 50 states, one block
    want = np.tile(one_block, (400, 1)).reshape(100, 200, 3)
    want[3, 7] = np.nan
    np.testing.assert_array_equal(tau, want)                  # every block, bit for bit
    assert status[3, 7] == model.BAD_INPUT and np.isnan(tau[3, 7]).all()
    assert (status == 0).sum() == 20_000 - 1
