"""Reference trajectories (deltagen.control.trajectories, .workspace)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROBOT_BY_NAME
from deltagen.control.trajectories import (Move, PickPlaceConfig, conveyor, joint_reference,
                                           pick_and_place, smoothstep7, straight_line)
from deltagen.control.workspace import WorkspaceProbe, benchmark_scale, usable_disc

RL5 = ROBOT_BY_NAME["autonox_rl5"]
CENTRE = (0.0, 0.0, -0.9)


def fd4(fun, t, h):
    """Fourth-order central difference of fun at t (truncation error h^4 f^(5) / 30)."""
    return (-fun(t + 2 * h) + 8 * fun(t + h) - 8 * fun(t - h) + fun(t - 2 * h)) / (12 * h)


def test_smoothstep7_ends_and_derivatives():
    u = np.linspace(0.0, 1.0, 2001)
    s, s1, s2, s3 = smoothstep7(u)
    assert s[0] == 0.0 and s[-1] == 1.0
    for d in (s1, s2, s3):
        assert abs(d[0]) < 1e-12 and abs(d[-1]) < 1e-12
    inner = u[10:-10]
    for k in range(3):
        fd = fd4(lambda v: smoothstep7(v)[k], inner, 1e-3)
        exact = smoothstep7(inner)[k + 1]
        assert np.max(np.abs(fd - exact)) < 1e-8 * np.max(np.abs(exact))
    assert np.all(np.diff(s) >= 0.0)  # monotone: no overshoot
    assert np.max(s1) == pytest.approx(35.0 / 16.0, rel=1e-6)


def test_pick_and_place_geometry_and_period():
    cfg = PickPlaceConfig(centre=CENTRE, cycle_time=0.6)
    traj = pick_and_place(cfg)
    t = np.linspace(0.0, cfg.cycle_time, 6001)
    x, xd, xdd, jerk = traj.evaluate(t, order=3)
    assert np.allclose(x[0], x[-1], atol=1e-12) and np.allclose(xd[[0, -1]], 0.0, atol=1e-12)
    assert np.ptp(x[:, 0]) == pytest.approx(cfg.width, rel=1e-9)
    assert np.ptp(x[:, 2]) == pytest.approx(cfg.height, rel=1e-9)
    assert np.allclose(x[:, 1], 0.0)
    assert x[:, 2].min() == pytest.approx(CENTRE[2], abs=1e-12)
    # the across move never runs at the bottom height: the gate clears the pick point
    low = x[:, 2] < CENTRE[2] + 1e-6
    assert np.all(np.abs(np.abs(x[low, 0]) - cfg.width / 2) < 1e-6)
    t_v, t_h = cfg.durations()
    assert 2 * t_v * (1 - cfg.overlap) + t_h == pytest.approx(cfg.cycle_time / 2)


def test_pick_and_place_is_jerk_continuous_and_consistent():
    traj = pick_and_place(PickPlaceConfig(centre=CENTRE, cycle_time=0.5, overlap=0.3))
    t = np.linspace(0.0, 1.0, 200001)  # two periods, 5 us apart
    derivs = traj.evaluate(t, order=3)
    for k in range(3):
        fd = fd4(lambda v: traj.evaluate(v, order=3)[k], t[::50], 1e-5)
        exact = derivs[k + 1][::50]
        assert np.max(np.abs(fd - exact)) < 1e-6 * np.max(np.abs(exact))
    # jerk continuous: its largest change over a time step shrinks in
    # proportion to the step (a jump anywhere would keep it at the jump size)
    def worst_step(delta):
        return np.max(np.abs(traj.evaluate(t + delta, order=3)[3] - derivs[3]))
    assert worst_step(1e-5) / worst_step(1e-6) > 8.0


def test_conveyor_and_line():
    v = np.array([0.3, -0.1, 0.0])
    x, xd, xdd = conveyor(CENTRE, v).evaluate(np.array([0.0, 0.5, 2.0]))
    assert np.allclose(x[2] - x[0], 2.0 * v) and np.allclose(xd, v) and np.allclose(xdd, 0.0)
    line = straight_line(CENTRE, (0.1, 0.2, -0.8), 0.4, start=0.1)
    x, xd, _ = line.evaluate(np.array([0.0, 0.1, 0.3, 0.5, 1.0]))
    assert np.allclose(x[0], CENTRE) and np.allclose(x[-1], (0.1, 0.2, -0.8))
    d = np.cross(x[2] - x[0], np.array((0.1, 0.2, -0.8)) - np.array(CENTRE))
    assert np.allclose(d, 0.0, atol=1e-14)  # on the line
    assert np.allclose(xd[[0, 1, 3, 4]], 0.0)


def test_joint_reference_matches_differentiated_ik(model):
    traj = pick_and_place(PickPlaceConfig(centre=CENTRE, cycle_time=0.6))
    t = np.linspace(0.0, 0.6, 12001)
    ref = joint_reference(model, RL5, traj, t)
    h = t[1] - t[0]
    assert np.allclose(model.fk(RL5, ref.q), ref.x, atol=1e-9)
    for f, df in ((ref.q, ref.qd), (ref.qd, ref.qdd)):
        fd = np.gradient(f, h, axis=0)[2:-2]
        assert np.max(np.abs(fd - df[2:-2])) < 1e-4 * np.max(np.abs(df))


def test_bad_inputs_name_the_field(model):
    with pytest.raises(ValueError, match="overlap = 1.2"):
        PickPlaceConfig(centre=CENTRE, overlap=1.2)
    with pytest.raises(ValueError, match="cycle_time = -1"):
        PickPlaceConfig(centre=CENTRE, cycle_time=-1)
    with pytest.raises(ValueError, match="duration = 0"):
        Move(0.0, 0, (0.0, 0.0, 0.0))
    far = straight_line(CENTRE, (3.0, 0.0, -0.9), 1.0)
    with pytest.raises(ValueError, match="unreachable or singular"):
        joint_reference(model, RL5, far, np.linspace(0, 1, 11))


def test_usable_disc_is_usable(model):
    probe = WorkspaceProbe(z_steps=12, radius_steps=30, ring_points=24)
    z, r = usable_disc(model, RL5, probe)
    assert r > 0.0
    ang = np.linspace(0, 2 * np.pi, 50)
    inside = np.stack([0.95 * r * np.cos(ang), 0.95 * r * np.sin(ang), np.full(50, z)], -1)
    assert np.all(np.isfinite(model.ik(RL5, inside)))
    outside = np.array([[0.0, 0.0, 0.0], [RL5[2] + RL5[3] + RL5[0], 0.0, z]])
    assert np.all(np.isnan(model.ik(RL5, outside)[1]))
    assert benchmark_scale(0.1) == pytest.approx(0.9 * 0.2 / 0.305)
    assert benchmark_scale(1.0) == 1.0
