"""The C controller of examples/controller against the Python controller."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROBOT_BY_NAME
from deltagen.control import c_example
from deltagen.control.controllers import PDGains
from deltagen.control.experiments import TrackingSetup, run_tracking
from deltagen.control.plant import PlantConfig
from deltagen.control.trajectories import PickPlaceConfig, pick_and_place
from deltagen.description.params import RobotParams

RL5 = ROBOT_BY_NAME["autonox_rl5"]


@pytest.fixture(scope="module")
def exe(tmp_path_factory):
    return c_example.build(tmp_path_factory.mktemp("ctrl") / "controller")


@pytest.fixture(scope="module")
def python_run():
    """0.3 s of the closed loop (ff-dyn-shift, decoupled) with noise and quantisation."""
    setup = TrackingSetup(RobotParams(*RL5), cycle_time=0.3, cycles=1, gains=PDGains(50.0, 0.9),
                          plant=PlantConfig(noise_std=5e-6, encoder_counts=2 ** 16, seed=3),
                          plant_model="delta_model", kinds=("ff-dyn-shift",))
    traj = pick_and_place(PickPlaceConfig(centre=(0.0, 0.0, -0.9), cycle_time=0.6))
    return setup, run_tracking(setup, traj)


def test_c_torques_agree_with_python_to_round_off(exe, python_run):
    setup, run = python_run
    out, timing = c_example.replay(exe, RL5, setup.gains.kp, setup.gains.kd,
                                   run.q_meas[0], run.qd_meas[0], run.refs, repeats=3)
    tau_py = run.tau[0]
    scale = np.max(np.abs(tau_py))
    assert scale > 10.0  # a real motion, not a robot at rest
    assert np.max(np.abs(out[:, :3] - tau_py)) < 1e-12 * scale
    assert np.allclose(out[:, :3], out[:, 3:6] + out[:, 6:9], rtol=0, atol=1e-12 * scale)
    assert 0 < timing["p05"] <= timing["median"] <= timing["p95"] <= timing["max"]
    print(f"\nC controller cycle: median {timing['median']} ns, p05 {timing['p05']} ns, "
          f"p95 {timing['p95']} ns, max {timing['max']} ns")


def test_c_controller_reports_a_failed_cycle(exe, python_run):
    """A measurement with no assembly (arm 2 folded) makes delta_fk fail: exit status 1."""
    _, run = python_run
    q_far = run.q_meas[0][:3].copy()
    q_far[1, 1] = np.pi
    with pytest.raises(RuntimeError, match="status 1"):
        c_example.replay(exe, RL5, 1.0, 1.0, q_far, run.qd_meas[0][:3], run.refs)
