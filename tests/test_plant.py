"""Closed-loop plant (deltagen.control.plant)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import ROBOT_BY_NAME
from deltagen.control.plant import Plant, PlantConfig, batch_params

RL5 = ROBOT_BY_NAME["autonox_rl5"]
Q0 = np.array([[0.3, 0.5, 0.4]])


def test_gravity_torque_holds_the_robot(model):
    plant = Plant(model, RL5, PlantConfig(encoder_counts=0), Q0, np.zeros((1, 3)))
    tau = plant.hold_torque()
    for _ in range(50):
        plant.step(tau)
    assert np.max(np.abs(plant.q - Q0)) < 1e-10
    plant.step(tau + np.array([5.0, 0.0, 0.0]))
    assert np.max(np.abs(plant.q - Q0)) > 1e-7  # and a torque change does move it


def test_rk4_matches_adaptive_integration(model):
    """Free motion under a constant torque, motor lag on, against scipy's DOP853."""
    cfg = PlantConfig(encoder_counts=0, motor_lag=2e-3, substeps=2)
    plant = Plant(model, RL5, cfg, Q0, np.zeros((1, 3)))
    tau0 = plant.hold_torque().copy()
    cmd = tau0 + np.array([[20.0, -10.0, 5.0]])
    for _ in range(100):
        plant.step(cmd)

    def rhs(_, y):
        q, qd, tau = y[:3], y[3:6], y[6:]
        return np.concatenate([qd, model.forward_dynamics(RL5, q, qd, tau),
                               (cmd[0] - tau) / cfg.motor_lag])

    sol = solve_ivp(rhs, (0.0, 0.1), np.concatenate([Q0[0], np.zeros(3), tau0[0]]),
                    method="DOP853", rtol=1e-12, atol=1e-12)
    assert np.max(np.abs(plant.q[0] - sol.y[:3, -1])) < 1e-8
    assert np.max(np.abs(plant.q[0] - Q0[0])) > 1e-3  # it did move


def test_motor_lag_is_first_order(model):
    cfg = PlantConfig(encoder_counts=0, motor_lag=2e-3, substeps=4)
    plant = Plant(model, RL5, cfg, Q0, np.zeros((1, 3)))
    plant.tau[:] = 0.0
    cmd = np.array([[10.0, -4.0, 2.0]])
    plant.step(cmd)
    expected = cmd * (1.0 - np.exp(-cfg.dt / cfg.motor_lag))
    assert np.allclose(plant.tau, expected, rtol=1e-4)


def test_saturation_and_quantisation(model):
    cfg = PlantConfig(tau_max=50.0, encoder_counts=4096, noise_std=0.0)
    plant = Plant(model, RL5, cfg, Q0, np.zeros((1, 3)))
    assert np.array_equal(plant.saturate(np.array([[80.0, -70.0, 10.0]])), [[50.0, -50.0, 10.0]])
    q_m, _ = plant.measure()
    res = 2 * np.pi / 4096
    assert np.allclose(q_m / res, np.round(q_m / res), atol=1e-9)
    assert np.max(np.abs(q_m - Q0)) <= res / 2 + 1e-15
    assert np.max(np.abs(q_m - Q0)) > 0.0


def test_noise_is_seeded(model):
    def draws(seed):
        plant = Plant(model, RL5, PlantConfig(encoder_counts=0, noise_std=1e-3, seed=seed),
                      np.repeat(Q0, 500, 0), np.zeros((500, 3)))
        return plant.measure()[0] - Q0

    a, b, c = draws(1), draws(1), draws(2)
    assert np.array_equal(a, b) and not np.allclose(a, c)
    assert np.std(a) == pytest.approx(1e-3, rel=0.05)


def test_batch_parameters_broadcast(model):
    p_light = RL5
    p_heavy = RL5[:5] + (2.0,) + RL5[6:]
    plant = Plant(model, batch_params([p_light, p_heavy]), PlantConfig(encoder_counts=0),
                  np.repeat(Q0, 2, 0), np.zeros((2, 3)))
    tau = np.zeros((2, 3))
    plant.step(tau)
    for b, p in enumerate((p_light, p_heavy)):
        single = Plant(model, p, PlantConfig(encoder_counts=0), Q0, np.zeros((1, 3)))
        single.step(tau[:1])
        assert np.allclose(plant.q[b], single.q[0], rtol=0, atol=1e-14)
    assert np.max(np.abs(plant.q[0] - plant.q[1])) > 1e-7  # the payload changed the fall


@pytest.mark.parametrize("field, value, words", [
    ("dt", 0.0, "dt = 0.0"), ("substeps", 0, "substeps = 0"),
    ("motor_lag", -1e-3, "motor_lag = -0.001"), ("tau_max", 0.0, "tau_max = 0.0"),
    ("encoder_counts", 1.5, "encoder_counts = 1.5"), ("noise_std", -1.0, "noise_std = -1.0"),
])
def test_bad_config_names_field(field, value, words):
    with pytest.raises(ValueError, match=words.replace(".", r"\.")):
        PlantConfig(**{field: value})


def test_too_long_step_for_the_lag_is_refused():
    with pytest.raises(ValueError, match="substeps = 1"):
        PlantConfig(dt=1e-2, substeps=1, motor_lag=2e-3)
