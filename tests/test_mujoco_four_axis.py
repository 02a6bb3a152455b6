"""The four-axis Delta's arms follow MuJoCo with the shaft as bodies and joints.

MuJoCo (deltagen.peers.mujoco_four_axis) gets the lumped rotary Delta plus the
shaft's tubes on a universal joint and a telescope, and does its own dynamics;
the emitted delta4 forward dynamics is integrated by RK4 at a tenth of
MuJoCo's step.  As in test_mujoco.py, MuJoCo's error is its own
discretisation (second order in its step), and the comparison can tell the
shaft's inertia apart: the same robot with massless tubes is far off.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest

from conftest import (DELTA4_NUMPY_MODEL, FOUR_AXIS_ROBOTS, load_numpy_model, massless_shaft,
                      sample_states4)
from deltagen.peers import mujoco_four_axis as m4j
from deltagen.peers.mjcf import SimOptions

T_END = 0.2
DT_REF = 1e-3          # sampling of the trajectories (s)
STEPS = (2e-4, 1e-4)   # MuJoCo's steps (s)
#: MuJoCo at 2e-4 s lies within this of the emitted model (measured 5.5e-8 rad).
TRAJ_TOL = 1e-5
CASES = [FOUR_AXIS_ROBOTS[0], FOUR_AXIS_ROBOTS[1], FOUR_AXIS_ROBOTS[4]]


def _torque(g0):
    def torque(t):
        tau = g0 * (0.8 + 0.3 * np.sin(25.0 * t))
        tau[3] = 0.0
        return tau
    return torque


def _rk4(model4, p4, q0, qd0, torque, dt=DT_REF / 10):
    """q (n_t, 4) of the emitted forward dynamics, sampled every DT_REF."""
    def f(t, y):
        return np.concatenate([y[4:], model4.forward_dynamics(p4, y[:4], y[4:], torque(t))])
    y, out = np.concatenate([q0, qd0]), []
    every = int(round(DT_REF / dt))
    for k in range(int(round(T_END / dt)) + 1):
        if k % every == 0:
            out.append(y[:4].copy())
        t = k * dt
        k1 = f(t, y)
        k2 = f(t + dt / 2, y + dt / 2 * k1)
        k3 = f(t + dt / 2, y + dt / 2 * k2)
        k4 = f(t + dt, y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return np.array(out)


@functools.lru_cache(maxsize=None)
def _runs(index):
    """(emitted, emitted with massless tubes, MuJoCo at each of STEPS): arm angles (n_t, 3)."""
    model4 = load_numpy_model(DELTA4_NUMPY_MODEL, "delta4_model")
    name, p4 = CASES[index]
    q, x, qd, _ = (a[0] for a in sample_states4(p4, 1, 3))
    qd0 = 0.3 * qd
    torque = _torque(model4.gravity(p4, q, x))
    ref = _rk4(model4, p4, q, qd0, torque)[:, :3]
    bare = _rk4(model4, massless_shaft(p4, p4[12] + p4[13]), q, qd0, torque)[:, :3]
    sims = []
    for dt in STEPS:
        sim = m4j.FourAxisSim(p4, SimOptions(timestep=dt, solref=(2 * dt, 1.0)))
        sims.append(sim.simulate(q[:3], qd0[:3], lambda t, qq, qqd: torque(t)[:3], T_END,
                                 every=int(round(DT_REF / dt))).q)
    return ref, bare, *sims


@pytest.mark.parametrize("index", range(len(CASES)), ids=[n for n, _ in CASES])
def test_arms_follow_mujoco_with_the_shaft(index):
    ref, bare, q_dt, q_half = _runs(index)
    assert ref.shape == q_dt.shape == q_half.shape
    err_dt = float(np.max(np.abs(q_dt - ref)))
    err_half = float(np.max(np.abs(q_half - ref)))
    travel = float(np.max(np.abs(ref - ref[0])))
    assert travel > 0.05, "the trajectory hardly moves"
    assert err_dt < TRAJ_TOL, f"MuJoCo and delta4 part by {err_dt:.2e} rad"
    assert err_half < err_dt / 3.0, "the difference does not shrink as dt^2"
    # the shaft's inertia and weight matter far beyond MuJoCo's own error
    assert float(np.max(np.abs(q_dt - bare))) > 100 * err_dt


def test_mjcf_has_the_shaft_and_its_closure():
    name, p4 = CASES[0]
    text = m4j.four_axis_mjcf(p4)
    for part in ('<joint name="shaft_ux"', '<joint name="shaft_uy"', '<joint name="shaft_slide"',
                 '<connect name="shaft" site1="shaft_end" site2="plate_centre"'):
        assert text.count(part) == 1, part
    with pytest.raises(ValueError, match="nineteen"):
        m4j.FourAxisSim(p4[:12])
