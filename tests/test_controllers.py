"""Codourey's controllers (deltagen.control.controllers, .experiments)."""

from __future__ import annotations

import re
from dataclasses import replace

import numpy as np
import pytest

import reference as ref
from conftest import PRESET_ROBOTS, ROBOT_BY_NAME, ROOT, sample_states
from deltagen.control.controllers import (CodoureyBank, CodoureyConfig, PDGains,
                                          feedforward_eq24, lumped_masses)
from deltagen.control.experiments import (TrackingSetup, format_table, mass_matrix_cut,
                                          run_tracking)
from deltagen.control.plant import PlantConfig
from deltagen.control.trajectories import straight_line
from deltagen.description.params import PARAM_NAMES, RobotParams

RL5 = ROBOT_BY_NAME["autonox_rl5"]


@pytest.mark.parametrize("name, p", PRESET_ROBOTS, ids=[n for n, _ in PRESET_ROBOTS])
def test_eq24_equals_the_inverse_dynamics_kernel(model, name, p):
    """Eq. 24 with X-ddot = J q-ddot + J-dot q-dot is the model's tau = M qdd + c + g."""
    q, x, qd, qdd = sample_states(model, p, 64, seed=4)
    jac = model.jacobian(p, q, x)
    xdd = np.einsum("...ij,...j->...i", jac, qdd) + model.jdot_qdot(p, q, x, qd)
    tau = feedforward_eq24(model, p, q, x, xdd, qdd)
    ref = model.inverse_dynamics(p, q, qd, qdd)
    assert np.max(np.abs(tau - ref)) < 1e-9 * np.max(np.abs(ref))


def test_lumped_masses_match_the_conventions_numbers():
    lm = lumped_masses(RL5)
    assert float(lm["m_nt"]) == pytest.approx(4.644, abs=5e-4)
    assert float(lm["I_b"]) == pytest.approx(1.006846, abs=5e-6)


def test_decoupled_feedback_is_mass_matrix_times_pd(model):
    gains = PDGains(omega=30.0, zeta=0.7)
    bank = CodoureyBank(model, RL5, [CodoureyConfig("pd", gains),
                                     CodoureyConfig("pd", gains, decouple=False)],
                        inertia=np.array([1.5, 1.6, 1.7]))
    q_m = np.array([[0.2, 0.3, 0.1], [0.2, 0.3, 0.1]])
    qd_m = np.array([[0.5, -0.2, 0.1]] * 2)
    q_d, qd_d = np.array([0.21, 0.29, 0.12]), np.array([0.4, -0.1, 0.0])
    fb = bank.feedback(q_m, qd_m, q_d, qd_d)
    a = 900.0 * (q_d - q_m[0]) + 42.0 * (qd_d - qd_m[0])
    m = model.mass_matrix(RL5, q_m[0], model.fk(RL5, q_m[0]))
    assert np.allclose(fb[0], m @ a, rtol=1e-12)
    assert np.allclose(fb[1], np.array([1.5, 1.6, 1.7]) * a, rtol=1e-12)
    assert abs(m[0, 1]) > 0.05 * m[0, 0]  # the coupling the decoupling removes is real


def test_config_errors_name_the_field():
    with pytest.raises(ValueError, match="kind = 'pid'"):
        CodoureyConfig(kind="pid")
    with pytest.raises(ValueError, match="omega = -1"):
        PDGains(omega=-1.0)
    with pytest.raises(ValueError, match="payload_error = -0.5"):
        TrackingSetup(RobotParams(*RL5), payload_error=-0.5)


SHORT_MOVE = straight_line((-0.12, 0.0, -0.9), (0.12, 0.05, -0.88), 0.2)


@pytest.fixture(scope="module")
def short_run():
    """A 0.25 s fast straight move, payload mismatch 0.5 kg, T_m = 2 ms, seeded noise."""
    setup = TrackingSetup(RobotParams(*RL5), cycle_time=0.25, cycles=1, payload_error=0.5,
                          plant=PlantConfig(noise_std=2e-6, seed=7), plant_model="delta_model")
    return run_tracking(setup, SHORT_MOVE)


def test_feedforward_ordering(short_run):
    rms = {r["controller"]: r["rms_joint_mrad"] for r in short_run.table}
    plate = {r["controller"]: r["peak_plate_mm"] for r in short_run.table}
    assert rms["pd"] > rms["ff-const"] > rms["ff-dyn"] > rms["ff-dyn-shift"]
    assert plate["pd"] > plate["ff-dyn"] > plate["ff-dyn-shift"]
    assert rms["pd"] / rms["ff-dyn-shift"] > 3.0
    table = format_table(short_run.table)
    assert table.count("\n") == 5 and "ff-dyn-shift" in table


def test_plate_error_is_the_fk_of_the_joint_error(short_run):
    """The table's plate errors, recomputed independently: the plate from the
    reference Newton FK of the logged joints, the target from the Cartesian
    trajectory itself (not from the run's own fk or reference samples)."""
    assert short_run.q.shape == (4, short_run.t.size, 3)
    x = ref.fk_newton(RL5, short_run.q)
    assert np.allclose(x, short_run.x, atol=1e-12)
    target = SHORT_MOVE.evaluate(short_run.t)[0]
    err = np.linalg.norm(x - target, axis=-1)
    for b, row in enumerate(short_run.table):
        assert row["peak_plate_mm"] == pytest.approx(1e3 * err[b].max(), rel=1e-9)
        assert row["rms_plate_mm"] == pytest.approx(1e3 * np.sqrt(np.mean(err[b] ** 2)), rel=1e-9)


def test_mass_matrix_cut_summary():
    cut = mass_matrix_cut(RobotParams(*RL5), n=9)
    m = cut.m
    ok = np.isfinite(m[..., 0, 0])
    assert ok.sum() > 40
    assert np.allclose(m[ok], np.swapaxes(m[ok], -1, -2))
    diag = np.diagonal(m[ok], axis1=-2, axis2=-1)
    assert cut.diag_ratio == pytest.approx(diag.max() / diag.min())
    assert cut.diag_ratio > 1.0 and 0.0 < cut.coupling_mean_ratio <= cut.coupling_ratio
    # threefold symmetry: on the z axis (grid centre) all inertias and all couplings are equal
    centre = m[4, 4]
    assert np.allclose(np.diag(centre), centre[0, 0]) and np.allclose(centre[0, 1], centre[1, 2])


ROD_MODULE = ROOT / "generated" / "python" / "delta_rod_model.py"


@pytest.mark.skipif(not ROD_MODULE.is_file(), reason="the forearms-as-rods model is not generated")
def test_rod_plant_is_the_default_and_keeps_the_ordering():
    """The plant is the rod model (a model the controller does not have) and the
    dynamic feedforward still wins over the PD."""
    setup = TrackingSetup(RobotParams(*RL5), cycle_time=0.25, cycles=1, payload_error=0.5,
                          plant=PlantConfig(noise_std=2e-6, seed=7),
                          kinds=("pd", "ff-dyn", "ff-dyn-shift"))
    traj = straight_line((-0.12, 0.0, -0.9), (0.12, 0.05, -0.88), 0.2)
    rod = run_tracking(setup, traj)
    assert rod.plant_model == "delta_rod_model"
    rms = {r["controller"]: r["rms_joint_mrad"] for r in rod.table}
    assert rms["pd"] > rms["ff-dyn"] > rms["ff-dyn-shift"]
    lumped = run_tracking(replace(setup, plant_model="delta_model"), traj)
    assert np.max(np.abs(rod.q - lumped.q)) > 1e-4  # rad: the two plants really differ


def test_exact_model_and_matched_shift_track_almost_perfectly():
    """Plant = controller model, no payload error, no noise: the only delays
    are the zero-order hold (dt/2) and the current rise T_m.  Advancing the
    feedforward by exactly those leaves an error orders below the PD's."""
    traj = straight_line((-0.12, 0.0, -0.9), (0.12, 0.05, -0.88), 0.2)
    rows = {}
    for lag, shift in ((0.0, 0.5e-3), (2e-3, 2e-3), (2e-3, 2.5e-3)):
        setup = TrackingSetup(RobotParams(*RL5), cycle_time=0.25, cycles=1, payload_error=0.0,
                              plant=PlantConfig(noise_std=0.0, motor_lag=lag),
                              plant_model="delta_model", kinds=("pd", "ff-dyn-shift"),
                              phase_shift=shift)
        rows[lag, shift] = {r["controller"]: r["rms_joint_mrad"]
                            for r in run_tracking(setup, traj).table}
    assert rows[0.0, 0.5e-3]["ff-dyn-shift"] < 1e-3 * rows[0.0, 0.5e-3]["pd"]
    assert rows[2e-3, 2.5e-3]["ff-dyn-shift"] < 0.5 * rows[2e-3, 2e-3]["ff-dyn-shift"]


def test_cli_simulate_prints_the_table(capsys):
    from deltagen.cli.app import main

    assert main(["simulate", "--cycle-time", "0.3", "--cycles", "1", "--plant-model",
                 "delta_model", "--tau-max", "400"]) == 0
    out = capsys.readouterr().out
    rows = [line for line in out.splitlines() if line.startswith("| ") and "mrad" not in line]
    assert [r.split("|")[1].strip() for r in rows] == ["pd", "ff-const", "ff-dyn", "ff-dyn-shift"]
    assert main(["simulate", "--cycles", "0"]) == 2
    assert "cycles = 0" in capsys.readouterr().err


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("args, message", [
    (["--cycle-time", "1e6"], r"--cycles 2 x --cycle-time 1000000\.0 s at --rate 1000 Hz: "
                              r"2e\+09 control steps, more than the limit of 100000"),
    (["--rate", "1e7"], r"at --rate 1e\+07 Hz: 1\.6e\+07 control steps, more than the limit"),
    (["--cycles", "100000"], r"--cycles 100000 x .* more than the limit of 100000"),
    (["--cycle-time", "0.001"], r"--cycle-time = 0\.001 s at --rate 1000 Hz: 1 control steps "
                                r"per cycle, need >= 100"),
    (["--cycle-time", "0"], r"--cycle-time = 0\.0 s: must be finite and > 0"),
    (["--rate", "10"], r"--rate 10 Hz: 8 control steps per cycle"),
    (["--rate", "150", "--motor-lag", "0.001"], r"--rate = 150 Hz: too slow for --motor-lag "
                                                r"0\.001 s .*need --rate >= 200 Hz"),
    (["--seed", "-1"], r"--seed = -1: must be an integer >= 0"),
    (["--plant-model", "../python/delta_model"], r"--plant-model = '\.\./python/delta_model': "
                                                 r".*must be a module name, not a path"),
    (["--plant-model", "bogus"], r"--plant-model = 'bogus': unknown model module 'bogus'; "
                                 r"emitted modules in .*delta_model"),
    (["--robot", ""], r"--robot = '': empty"),
    (["--preset", "../robots/autonox_rl5"], r"a preset is a name, not a path"),
])
def test_cli_simulate_refuses_bad_options_naming_them(capsys, args, message):
    from deltagen.cli.app import main

    assert main(["simulate", "--controller", "pd", *args]) == 2
    assert re.search(message, _one_line_error(capsys))


def test_cli_simulate_reports_a_diverged_loop_in_one_line_with_exit_1(capsys):
    from deltagen.cli.app import main

    assert main(["simulate", "--controller", "pd", "--cycles", "1", "--noise", "0.5"]) == 1
    err = _one_line_error(capsys)
    assert re.match(r"deltagen: the closed loop diverged before t = 0\.0\d+ s \(controller pd\)",
                    err), err


def test_the_applied_torque_is_the_saturated_command(capsys):
    from deltagen.cli.app import main

    setup = TrackingSetup(RobotParams(*RL5), cycle_time=0.3, cycles=1, kinds=("pd",),
                          plant=PlantConfig(tau_max=50.0), plant_model="delta_model")
    res = run_tracking(setup)
    assert np.max(np.abs(res.tau)) > 100.0          # the command exceeds the limit ...
    assert np.max(np.abs(res.tau_applied)) == 50.0  # ... the motors get at most the limit
    np.testing.assert_array_equal(res.tau_applied, np.clip(res.tau, -50.0, 50.0))
    assert main(["simulate", "--controller", "pd", "--cycle-time", "0.3", "--cycles", "1",
                 "--plant-model", "delta_model", "--tau-max", "50"]) == 0
    line = capsys.readouterr().out.splitlines()[-1]
    assert re.fullmatch(r"peak \|tau\| per controller \(N m\), commanded / applied \(limit "
                        r"--tau-max 50\): pd \d+\.\d / 50\.0", line), line


def test_tracking_setup_needs_enough_steps_per_cycle():
    with pytest.raises(ValueError, match=r"TrackingSetup\.cycle_time = 0\.05 s with plant\.dt = "
                                         r"0\.001 s: 50 control steps per cycle, need >= 100"):
        TrackingSetup(RobotParams(*RL5), cycle_time=0.05)
    with pytest.raises(ValueError, match=r"PlantConfig\.seed = -1: must be an integer >= 0"):
        PlantConfig(seed=-1)


def test_cli_figure_out_directory_grid_bound_and_robot_without_disc(tmp_path, capsys):
    from deltagen.cli.app import main

    assert main(["figure", "mass-matrix", "--grid", "8", "--out", str(tmp_path)]) == 0
    written = tmp_path / "mass-matrix_autonox_rl5.png"
    assert f"wrote {written}\n" in capsys.readouterr().out and written.is_file()
    assert main(["figure", "mass-matrix", "--grid", "8", "--out", str(tmp_path / "m")]) == 2
    assert ("no such directory (deltagen creates none: make it first) and not a file name "
            "ending in .png") in _one_line_error(capsys)
    assert not (tmp_path / "m.png").exists()
    for grid in ("100000", "1"):
        assert main(["figure", "mass-matrix", "--grid", grid, "--out", str(tmp_path)]) == 2
        assert f"--grid = {grid}: must be an integer in [2, 1001]" in _one_line_error(capsys)
    tight = tmp_path / "tight.toml"  # closes only in a thin shell: no usable disc
    # masses scaled with the size, so the file is plausible and only the disc fails
    values = dict(zip(PARAM_NAMES, RL5), l_a=0.1, l_b=0.106, m_plate=0.05, m_forearm=0.015,
                  m_arm=0.05, m_elbow=0.003, i_motor=0.001)
    tight.write_text("[params]\n" + "".join(f"{k} = {v!r}\n" for k, v in values.items()))
    assert main(["figure", "mass-matrix", "--robot", str(tight), "--out", str(tmp_path)]) == 2
    assert "the workspace probe found no disc" in _one_line_error(capsys)


def test_a_controller_runs_the_same_whichever_others_run_beside_it(short_run):
    """Each controller alone gives, bit for bit, its row of the four-controller batch
    (noise 2 µrad: the plant's noise used to be drawn jointly for the batch, so a
    controller's noise depended on how many ran beside it)."""
    setup = short_run.setup
    for b, kind in enumerate(setup.kinds):
        alone = run_tracking(replace(setup, kinds=(kind,)), SHORT_MOVE)
        for name in ("q", "tau", "q_meas", "tau_applied"):
            np.testing.assert_array_equal(getattr(alone, name)[0], getattr(short_run, name)[b],
                                          err_msg=f"{kind}: {name}")
        assert alone.table[0] == short_run.table[b]
    pair = run_tracking(replace(setup, kinds=("ff-dyn-shift", "pd")), SHORT_MOVE)
    np.testing.assert_array_equal(pair.q[1], short_run.q[0])
