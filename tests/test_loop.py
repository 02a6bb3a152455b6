"""Margins and bandwidth of the sampled joint loop (deltagen.control.loop), against
closed-form limits, the closed-loop poles and simulation (control/loop_sim.py)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROBOT_BY_NAME
from deltagen.control.loop import (JointLoop, closed_loop_poles, loop_response, margins,
                                   stability_limit)
from deltagen.control.loop_sim import simulated_margins

RL5 = ROBOT_BY_NAME["autonox_rl5"]


def test_fast_sampling_gives_the_continuous_pd_margins():
    """dt -> 0, no lag: L = (K_d s + K_p) / s^2; |L| = 1 at w^2 = (K_d^2 + sqrt(K_d^4 +
    4 K_p^2)) / 2 with phase margin atan(K_d w / K_p); no phase crossover below the
    Nyquist frequency's neighbourhood, so a huge gain margin."""
    loop = JointLoop(omega=40.0, zeta=1.0, dt=1e-6, motor_lag=0.0)
    m = margins(loop)
    kp, kd = loop.kp, loop.kd
    wc = np.sqrt((kd ** 2 + np.sqrt(kd ** 4 + 4 * kp ** 2)) / 2)
    assert m.gain_crossover == pytest.approx(wc, rel=1e-4)
    assert m.phase_margin == pytest.approx(np.degrees(np.arctan(kd * wc / kp)), abs=0.02)
    assert m.gain_margin > 1e3


def test_the_gain_margin_is_where_the_closed_loop_poles_leave_the_unit_circle():
    for loop in (JointLoop(), JointLoop(delay=1), JointLoop(motor_lag=0.0, omega=60.0),
                 JointLoop(delay=2, zeta=0.7)):
        gm = margins(loop).gain_margin
        assert stability_limit(loop) == pytest.approx(gm, rel=1e-6)
        assert np.max(np.abs(closed_loop_poles(loop, 0.99 * gm))) < 1.0
        assert np.max(np.abs(closed_loop_poles(loop, 1.01 * gm))) > 1.0


def test_delay_and_lag_cost_margin():
    base, late, no_lag = margins(JointLoop()), margins(JointLoop(delay=1)), margins(
        JointLoop(motor_lag=0.0))
    # one tick at the crossover w_c costs w_c dt rad of phase
    assert base.phase_margin - late.phase_margin == pytest.approx(
        np.degrees(base.gain_crossover * 1e-3), rel=1e-3)
    assert late.gain_margin < 0.6 * base.gain_margin
    assert no_lag.phase_margin > base.phase_margin and no_lag.gain_margin > base.gain_margin


@pytest.mark.parametrize("delay", [0, 1])
def test_simulation_goes_unstable_at_the_predicted_gain_margin(model, delay):
    """The nonlinear robot (lumped model, decoupled PD, 1 urad steps) at the centre of
    the RL5's disc: the gain factor where the oscillation stops decaying, and the
    bandwidth of its step response, as predicted (measured: 13.18 / 13.16 and
    6.78 / 6.77; 128.8 / 128.9 and 143.9 / 143.9 rad/s)."""
    loop = JointLoop(delay=delay)
    m = margins(loop)
    q0 = model.ik(RL5, np.array([0.0, 0.0, -0.841]))
    limit, bw = simulated_margins(model, RL5, q0, loop, m.gain_margin)
    assert limit == pytest.approx(m.gain_margin, rel=0.01)
    assert bw == pytest.approx(m.bandwidth, rel=0.003)


def test_cli_loop_prints_the_margins(capsys):
    from deltagen.cli import main

    assert main(["loop", "--delay", "1"]) == 0
    out = capsys.readouterr().out
    assert "gain margin 6.771" in out and "phase margin 57.72 deg" in out
    assert main(["loop", "--preset", "clavel_delta"]) == 2
    assert "only --check and --gearbox use a robot" in capsys.readouterr().err
    assert main(["loop", "--gearbox", "--encoder", "link"]) == 0
    out = capsys.readouterr().out
    assert "encoder on the link" in out and "(UNSTABLE at these gains)" in out
    assert main(["loop", "--encoder", "link"]) == 2
    assert main(["loop", "--gearbox", "--preset", "clavel_delta"]) == 2
    assert "no [gearbox] table" in capsys.readouterr().err
    assert main(["loop", "--delay", "-2"]) == 2
    assert "--delay = -2" in capsys.readouterr().err


def test_bad_loop_names_the_field():
    with pytest.raises(ValueError, match="JointLoop.motor_lag = -1"):
        JointLoop(motor_lag=-1.0)


# ------------------------------------------------------------------ with the two-mass drive
def _rl5_two_mass(model, encoder="motor", delay=0):
    from deltagen.control.loop_sim import two_mass_loop
    from deltagen.description.limits import load_gearbox
    from deltagen.description.params import preset_path

    q0 = model.ik(RL5, np.array([0.0, 0.0, -0.841]))
    gb = load_gearbox(preset_path("autonox_rl5"))
    return two_mass_loop(model, RL5, q0, JointLoop(delay=delay), gb, encoder), q0


def test_the_two_mass_plant_has_the_drive_resonance_and_a_rigid_limit():
    from deltagen.control.loop import continuous_plant

    loop = JointLoop(stiffness=3e4, damping=0.0, j_motor=0.6, j_link=0.8, motor_lag=0.0)
    eig = np.linalg.eigvals(continuous_plant(loop)[0])
    assert np.max(eig.imag) == pytest.approx(np.sqrt(3e4 * (1 / 0.6 + 1 / 0.8)), rel=1e-12)
    # below the resonance the stiff drive is the rigid joint, to O(w^2 / w_res^2)
    w = np.linspace(1.0, 100.0, 50)
    rigid = loop_response(JointLoop(), w)
    off, bound = [], []
    for k in (1e5, 1e6):
        off.append(np.max(np.abs(loop_response(JointLoop(stiffness=k, j_motor=0.6, j_link=0.8),
                                               w) / rigid - 1.0)))
        bound.append(2.0 * 100.0 ** 2 / (k * (1 / 0.6 + 1 / 0.8)))
    assert off[0] < bound[0] and off[1] < bound[1]
    assert 7.0 < off[0] / off[1] < 13.0


def test_compliance_halves_the_gain_margin_and_the_simulation_agrees(model):
    """RL5's assumed gearbox (3e4 N m/rad) behind the motor encoder: gain margin 6.0
    instead of 13.2; the simulated robot with the two-mass plant goes unstable there
    (measured 6.01) and has the predicted bandwidth (108.3 / 108.4 rad/s)."""
    loop, q0 = _rl5_two_mass(model)
    m = margins(loop)
    assert m.gain_margin < 0.5 * margins(JointLoop()).gain_margin
    limit, bw = simulated_margins(model, RL5, q0, loop, m.gain_margin, duration=0.8)
    assert limit == pytest.approx(m.gain_margin, rel=0.01)
    assert bw == pytest.approx(m.bandwidth, rel=0.003)


def test_the_encoder_on_the_arm_is_predicted_unstable_and_is(model):
    """Non-collocated: the PD's derivative acts across the drive's resonance; the
    gain margin is below 1 (0.58), as `simulate --gearbox --encoder link` diverges.
    Simulated: the oscillation decays at 0.9 x the margin, grows at the nominal gains."""
    from deltagen.control.loop_sim import growth

    loop, q0 = _rl5_two_mass(model, encoder="link")
    m = margins(loop)
    assert m.gain_margin < 1.0
    g = growth(model, RL5, q0, loop, [0.9 * m.gain_margin, 1.0])
    assert g[0] < 1.0 < g[1]
