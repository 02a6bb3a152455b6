"""deltagen cycle: the fixed-path optimum against toppra, every returned trajectory
re-evaluated through the emitted inverse dynamics, the free path against the
fixed one, the rod-model plant, and the motor limits of the robot files."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from deltagen.cycle import solve as S
from deltagen.cycle.path import read_path_csv, spline_path
from deltagen.cycle.topp import InfeasiblePathError, topp
from deltagen.cycle.trajectory import Trajectory, integration_residual, path_cycle
from deltagen.cycle.verify import fixed_planner, plant_margin, torque_ratio
from deltagen.description.limits import MotorLimits, load_limits, violations
from deltagen.description.params import RobotDescriptionError, load_robot, preset_names, preset_path
from deltagen.checking.runtime import generated_model

PRESET = "autonox_rl5"
PAYLOAD = 1.0
LIMIT_SLACK = 0.01          # limits held to 1 % when re-evaluated


@pytest.fixture(scope="module")
def cli_json(tmp_path_factory):
    """The contract run of the issue, with a figure into a directory, once for the
    module (about 15 s)."""
    folder = tmp_path_factory.mktemp("cycle")
    res = subprocess.run([sys.executable, "-m", "deltagen", "cycle", "--preset", PRESET,
                          "--payload", str(PAYLOAD), "--json", "--figure", str(folder)],
                         capture_output=True, text=True, check=True)
    return json.loads(res.stdout), res.stderr, folder


@pytest.fixture(scope="module")
def setup():
    robot = replace(load_robot(preset_path(PRESET)), m_payload=PAYLOAD)
    return S.CycleSetup(robot, load_limits(preset_path(PRESET)))


def _trajectory(block: dict) -> Trajectory:
    return Trajectory(*(np.asarray(block[k], float) for k in ("t", "x", "q", "qd", "qdd", "tau")))


def test_json_is_one_object_with_the_contract_keys(cli_json):
    out = cli_json[0]
    assert {"robot", "payload_kg", "model", "limits", "path", "fixed_path", "free_path",
            "cycles_per_minute"} <= set(out)
    assert out["robot"] == PRESET and out["payload_kg"] == PAYLOAD and out["model"] == "delta_model"
    assert out["limits"]["tau_max"] == list(load_limits(preset_path(PRESET)).tau_max)
    for key in ("fixed_path", "free_path"):
        block = out[key]
        n = len(block["t"])
        assert all(np.shape(block[k]) == (n, 3) for k in ("x", "q", "qd", "qdd", "tau"))
        assert np.max(np.diff(block["t"])) <= 1e-3 + 1e-12
        assert block["t"][0] == 0.0 and block["t"][-1] == pytest.approx(block["time_s"])
        assert out["cycles_per_minute"][key] == pytest.approx(60.0 / block["time_s"])
    x = np.asarray(out["path"]["x"])
    assert np.allclose(x[0], x[-1]) and np.ptp(x[:, 0]) == pytest.approx(0.305)
    figure = cli_json[2] / f"cycle_{PRESET}.png"
    assert figure.stat().st_size > 20_000 and list(cli_json[2].iterdir()) == [figure]
    assert "warning" not in cli_json[1]


def test_free_path_is_faster_than_the_fixed_one(cli_json):
    out = cli_json[0]
    assert out["free_path"]["time_s"] < 0.95 * out["fixed_path"]["time_s"]
    assert all(s["status"] == "Solve_Succeeded" for s in out["free_path"]["ipopt"])


@pytest.mark.parametrize("key", ["fixed_path", "free_path"])
def test_every_returned_trajectory_holds_the_limits_through_the_inverse_dynamics(cli_json, key):
    out = cli_json[0]
    traj = _trajectory(out[key])
    model = generated_model("delta_model")
    robot = replace(load_robot(preset_path(PRESET)), m_payload=PAYLOAD)
    tau = model.inverse_dynamics(robot.as_tuple(), traj.q, traj.qd, traj.qdd)
    assert np.max(np.abs(tau - traj.tau)) < 1e-9 * np.max(np.abs(tau))
    lim = load_limits(preset_path(PRESET))
    assert violations(lim, traj.t, traj.qd, tau, LIMIT_SLACK) == []
    # rest at the pick point at both ends, and the plate where fk puts it
    assert np.all(traj.qd[[0, -1]] == pytest.approx(0.0, abs=1e-9))
    pick = np.asarray(out["path"]["x"][0])
    assert np.allclose(traj.x[[0, -1]], pick, atol=1e-6)
    assert np.allclose(model.fk(robot.as_tuple(), traj.q), traj.x, atol=1e-9)
    # q is the integral of qd at the JSON rate (qdd is checked finer below)
    assert integration_residual(traj)[1] < 1e-3


def test_qdd_integrates_to_qd_and_qd_to_q(setup):
    res = S.solve_cycle(replace(setup, phases=(8, 24, 8), max_iter=60))
    model, p = generated_model(setup.model), setup.robot.as_tuple()
    for traj in (path_cycle(model, p, list(zip(res.legs, res.profiles)), 5e-5),
                 S.free_cycle(model, p, res.solutions, 5e-5)):
        e_qd, e_q = integration_residual(traj)
        assert e_qd < 0.01 and e_q < 1e-4
        assert torque_ratio(traj, setup.limits) < 1.0 + LIMIT_SLACK
    # the free path obeys the clearance rule and ends at the place point at rest
    w, n, length = res.clearance.frame()
    rel = res.free.x - res.clearance.pick
    d, h = rel @ w, rel @ n
    inside = (d > res.clearance.corner + 1e-4) & (d < length - res.clearance.corner - 1e-4)
    assert np.min(h[inside]) > res.clearance.height - 1e-3
    assert res.solutions[0].qd[-1] == pytest.approx(np.zeros(3), abs=1e-9)


@pytest.mark.parametrize("reverse", [False, True])
def test_fixed_path_optimum_matches_toppra_within_one_percent(setup, reverse):
    pytest.importorskip("toppra")
    from deltagen.cycle.crosscheck import toppra_time

    model, p = generated_model(setup.model), setup.robot.as_tuple()
    leg = S.cycle_legs(model, setup)[0]
    leg = leg.reversed() if reverse else leg
    ours = topp(model, p, leg, setup.limits, 1000).time
    theirs = toppra_time(model, p, leg, setup.limits, 1000, samples=8000)
    assert abs(theirs / ours - 1.0) < 0.01


def test_topp_is_the_limit_not_a_safe_guess(setup):
    """The optimum touches a limit, and a 1 % faster uniform rescaling breaks one."""
    model, p = generated_model(setup.model), setup.robot.as_tuple()
    leg = S.cycle_legs(model, setup)[0]
    prof = topp(model, p, leg, setup.limits, 400)
    traj = path_cycle(model, p, [(leg, prof)])
    assert torque_ratio(traj, setup.limits) > 0.999
    fast = replace(prof, x=prof.x * 1.01 ** 2, u=prof.u * 1.01 ** 2, t=prof.t / 1.01)
    assert torque_ratio(path_cycle(model, p, [(leg, fast)]), setup.limits) > 1.0 + 1e-3


def test_rod_plant_excess_and_the_margin_that_removes_it(setup):
    model, rod = generated_model("delta_model"), generated_model("delta_rod_model")
    p = setup.robot.as_tuple()
    legs = S.cycle_legs(model, setup)[0]
    legs = (legs, legs.reversed())
    # limits that bind the torques hard, so the plant difference shows
    tight = replace(setup.limits, tau_max=(60.0, 60.0, 60.0))
    m = plant_margin(fixed_planner(model, p, legs, 400), rod, p, tight)
    assert m.ratio_after <= 1.0 and m.factor <= 1.0
    assert (m.factor < 1.0) == (m.ratio > 1.0)
    assert m.time_after >= m.time


def test_gravity_beyond_tau_max_is_refused_by_name(setup):
    model, p = generated_model(setup.model), setup.robot.as_tuple()
    leg = S.cycle_legs(model, setup)[0]
    weak = MotorLimits((5.0, 5.0, 5.0), (10.0, 10.0, 10.0), "test")
    with pytest.raises(InfeasiblePathError, match=r"gravity torque at rest .* tau_max"):
        topp(model, p, leg, weak, 100)


def test_user_path_from_csv(tmp_path, setup):
    model, p = generated_model(setup.model), setup.robot.as_tuple()
    leg = S.cycle_legs(model, setup)[0]
    pts = leg.evaluate(np.linspace(0.0, leg.length, 60))[0]
    csv = tmp_path / "path.csv"
    csv.write_text("x,y,z\n" + "\n".join(",".join(f"{v:.9f}" for v in r) for r in pts) + "\n")
    back = read_path_csv(csv)
    assert np.allclose(back, pts)
    spline = spline_path(back)
    assert np.allclose(spline.evaluate(np.array([0.0, spline.length]))[0], pts[[0, -1]])
    t_spline = topp(model, p, spline, setup.limits, 600).time
    t_exact = topp(model, p, leg, setup.limits, 600).time
    assert abs(t_spline / t_exact - 1.0) < 0.05
    bad = tmp_path / "bad.csv"
    bad.write_text("0,0,-0.8\n0.1,0,-0.8,7\n")
    with pytest.raises(ValueError, match=r"row 2 has 4 values"):
        read_path_csv(bad)


def test_every_preset_has_limits_with_their_standing():
    for name in preset_names():
        lim = load_limits(preset_path(name))
        assert lim.source.strip() and len(lim.tau_max) == 3 and len(lim.qd_max) == 3


def test_missing_or_bad_limits_are_named(tmp_path):
    body = preset_path(PRESET).read_text().split("[limits]")[0]
    bare = tmp_path / "bare.toml"
    bare.write_text(body)
    with pytest.raises(RobotDescriptionError, match=r"no \[limits\] table.*tau_max.*qd_max"):
        load_limits(bare)
    half = tmp_path / "half.toml"
    half.write_text(body + "[limits]\ntau_max = [1.0, 1.0, 1.0]\n")
    with pytest.raises(RobotDescriptionError, match=r"missing key\(s\) qd_max, source"):
        load_limits(half)
    neg = tmp_path / "neg.toml"
    neg.write_text(body + '[limits]\ntau_max = [1.0, -1.0, 1.0]\nqd_max = [1, 1, 1]\nsource = "x"\n')
    with pytest.raises(RobotDescriptionError, match=r"tau_max = \[1.0, -1.0, 1.0\] N m"):
        load_limits(neg)
    res = subprocess.run([sys.executable, "-m", "deltagen", "cycle", "--robot", str(bare)],
                         capture_output=True, text=True)
    assert res.returncode == 2 and "tau_max" in res.stderr and "qd_max" in res.stderr


def test_simulate_reports_an_infeasible_cycle_and_strict_refuses_it(capsys):
    from deltagen.cli.app import main

    args = ["simulate", "--preset", PRESET, "--rate", "250", "--cycle-time", "0.4",
            "--cycles", "1", "--controller", "pd"]
    assert main(args) == 0
    warn = capsys.readouterr()
    assert "reference trajectory exceeds the motor limits: |tau_1|" in warn.err
    assert "controller pd" in warn.err and "over tau_max = 240" in warn.err
    assert main(args + ["--strict"]) == 1
    strict = capsys.readouterr()
    assert "refused (--strict)" in strict.err and "| pd |" not in strict.out
    slow = args[:5] + ["--cycle-time", "3.0", "--cycles", "1", "--controller", "ff-dyn",
                       "--strict"]
    assert main(slow) == 0
    assert "exceeds" not in capsys.readouterr().err


def test_task_space_runs_are_checked_against_the_limits():
    from deltagen.control import feasibility
    from deltagen.control.experiments import thesis_sim
    from deltagen.control.task_space import TaskCase, simulate

    robot = load_robot(preset_path(PRESET))
    sim = thesis_sim(robot, duration=0.3)
    res = simulate(sim, [TaskCase("p-cart")])
    qd_peak = np.nanmax(np.abs(np.gradient(res.q[0], res.t, axis=0)), axis=0)
    roomy = MotorLimits((1e4,) * 3, tuple(2.0 * qd_peak), "test")
    assert feasibility.task_excess(res, roomy) == []
    slow = replace(roomy, qd_max=tuple(0.5 * qd_peak))
    lines = feasibility.task_excess(res, slow)
    assert lines and all("task-space case p-cart" in line and "over qd_max" in line
                         for line in lines)


def test_lumping_names_the_presets_whose_comparison_cycle_exceeds_their_limits():
    from deltagen.analysis.lumping import cycle_excess

    fast = cycle_excess(0.5)
    assert any(line.startswith("deltagen: warning: autonox_rl5's 0.5 s comparison cycle")
               and "|tau_1|" in line for line in fast)
    assert any(line.startswith("deltagen: warning: hobby_delta's") and "|qd_1|" in line
               for line in fast)
    # the IRB 360-like preset's 150 N m and 10.5 rad/s hold that cycle
    assert not any("irb360_like" in line for line in fast)


def test_clearance_rule_holds_on_the_rating_path_and_not_on_a_low_hop(setup):
    from deltagen.cycle.ocp import clearance_shortfall

    model = generated_model(setup.model)
    leg, clearance, _ = S.cycle_legs(model, setup)
    on_leg = leg.evaluate(np.linspace(0.0, leg.length, 4001))[0]
    assert clearance_shortfall(clearance, on_leg) == (0.0, pytest.approx(np.nan, nan_ok=True))
    hop = on_leg.copy()
    hop[:, 2] = clearance.pick[2] + 0.5 * (hop[:, 2] - clearance.pick[2])   # half as high
    short, d = clearance_shortfall(clearance, hop)
    assert short == pytest.approx(clearance.height / 2, rel=1e-6)
    assert clearance.corner <= d <= 0.305 - clearance.corner


def test_figure_animation_warns_and_strict_refuses_the_fast_cycle(tmp_path, capsys):
    from deltagen.cli.app import main

    gif = tmp_path / "a.gif"
    assert main(["figure", "animation", "--out", str(gif), "--strict"]) == 1
    err = capsys.readouterr().err
    assert "refused (--strict): the reference trajectory exceeds the motor limits: |tau_1|" in err
    assert not gif.exists()
