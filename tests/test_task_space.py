"""The thesis's task-function controllers and their robustness analysis
(deltagen.control.task_space, .robustness, .camera)."""

from __future__ import annotations

import numpy as np
import pytest

import reference as ref
from conftest import ROBOT_BY_NAME, sample_states
from deltagen.control.camera import StereoCamera
from deltagen.control.robustness import analyse, compare, format_rows, k_prime, sweep_cases
from deltagen.control.task_space import (THESIS_BETA0, Estimates, TaskCase, TaskGains, TaskSim,
                                         ThesisFrame, simulate)
from deltagen.control.trajectories import conveyor
from deltagen.description.params import RobotParams

RL5 = ROBOT_BY_NAME["autonox_rl5"]
CAMERA = StereoCamera(centre=(0.0, 0.0, -0.2))
GAINS = TaskGains(kp=(10.0,) * 3, ki=(25.0,) * 3)


def test_frame_mapping_reproduces_the_thesis_ik(model):
    """theta from the thesis's (1.10)-(1.11) in its frame is -q (ours), with
    x_th = Rz(beta0) x and beta_i = phi_i + beta0."""
    q, x, _, _ = sample_states(model, RL5, 40, seed=11)
    fr = ThesisFrame()
    x_th = fr.to_thesis(x)
    assert np.allclose(x_th, np.einsum("ab,nb->na", ref.rz(THESIS_BETA0), x))
    a, b, c = ref.thesis_abc(RL5, x_th, ref.PHI + THESIS_BETA0)
    theta = 2 * np.arctan((-a - np.sqrt(a * a + b * b - c * c)) / (c - b))
    assert np.allclose(np.angle(np.exp(1j * (theta + q))), 0.0, atol=1e-9)
    assert np.allclose(fr.from_thesis(x_th), x)


def test_thesis_jacobians_are_inverse_and_signed(model):
    q, x, qd, _ = sample_states(model, RL5, 20, seed=12)
    fr = ThesisFrame()
    jt, jx = fr.j_theta(model, RL5, q, x), fr.j_x(model, RL5, q, x)
    assert np.allclose(jx @ jt, np.eye(3), atol=1e-10)
    # theta-dot = -q-dot and x_th-dot = Rz x-dot: J_theta maps one to the other
    xd = np.einsum("nij,nj->ni", model.jacobian(RL5, q, x), qd)
    assert np.allclose(np.einsum("nij,nj->ni", jt, fr.to_thesis(xd)), -qd, atol=1e-10)


def test_camera_signals_jacobian_and_inverse():
    x = np.array([[0.1, -0.2, -0.9], [-0.3, 0.05, -1.1]])
    s = CAMERA.signals(x)
    assert np.allclose(CAMERA.position(s), x, atol=1e-12)
    h = 1e-6
    fd = np.stack([(CAMERA.signals(x + h * e) - CAMERA.signals(x - h * e)) / (2 * h)
                   for e in np.eye(3)], -1)
    assert np.allclose(CAMERA.jacobian(x), fd, rtol=1e-7, atol=1e-6)
    assert np.all(np.linalg.det(CAMERA.jacobian(x)) != 0)
    turned = StereoCamera(centre=(0.05, -0.02, -0.2), yaw=0.7)
    assert np.allclose(turned.position(turned.signals(x)), x, atol=1e-12)
    fd = np.stack([(turned.signals(x + h * e) - turned.signals(x - h * e)) / (2 * h)
                   for e in np.eye(3)], -1)
    assert np.allclose(turned.jacobian(x), fd, rtol=1e-7, atol=1e-6)
    assert not np.allclose(turned.signals(x), StereoCamera(centre=(0.05, -0.02, -0.2)).signals(x))
    with pytest.raises(ValueError, match="not below the camera"):
        CAMERA.signals([0.0, 0.0, 0.1])
    with pytest.raises(ValueError, match="focal = -1"):
        StereoCamera(focal=-1.0)


@pytest.fixture(scope="module")
def run():
    robot = RobotParams(*RL5)
    sim = TaskSim(robot, conveyor((-0.15, -0.07, -0.9), (0.2, 0.1, 0.0)), CAMERA,
                  duration=1.5, start_offset=(0.0, 0.0, 0.0))
    wrong = RobotParams(*RL5[:2], 1.08 * RL5[2], 0.95 * RL5[3], *RL5[4:])
    d_c = (1.2, 0.8, 1.0)
    cases = [TaskCase("p-cart", GAINS, Estimates(d_c, (0.005, -0.003, 0.002)), "dc"),
             TaskCase("pi-cart", GAINS, Estimates(d_c, (0.005, -0.003, 0.002)), "dc"),
             TaskCase("p-sensor", GAINS, Estimates(d_c, (4.0, -3.0, 2.0)), "dc"),
             TaskCase("pi-sensor", GAINS, Estimates(d_c), "dc"),
             TaskCase("p-cart", GAINS, Estimates(robot=wrong), "params"),
             TaskCase("p-cart", GAINS, Estimates((1.0, -1.0, 1.0)), "flip"),
             TaskCase("p-cart", TaskGains(kp=(900.0,) * 3), Estimates((2.5,) * 3), "fast"),
             TaskCase("p-sensor", GAINS, Estimates((0.25, 4.0, 0.25), camera=StereoCamera(
                 centre=CAMERA.centre, yaw=np.radians(35.0))), "yaw"),
             TaskCase("p-cart", TaskGains(kp=(0.05,) * 3), Estimates(d_c), "slow")]
    res = simulate(sim, cases)
    return res, compare(res)


def test_p_steady_error_matches_the_prediction(run):
    _, rows = run
    for r in rows[0], rows[2]:
        assert np.linalg.norm(r["predicted"]) > 1.0  # mm or px: a real error
        assert np.allclose(r["simulated"], r["predicted"], rtol=2e-3,
                           atol=2e-3 * np.linalg.norm(r["predicted"]))
    r = rows[4]  # wrong parameters: K' varies along the path, the prediction is quasi-static
    assert np.linalg.norm(r["simulated"] - r["predicted"]) < 0.15 * np.linalg.norm(r["predicted"])


def test_pi_removes_the_steady_error(run):
    _, rows = run
    for p_row, pi_row in ((rows[0], rows[1]), (rows[2], rows[3])):
        assert np.all(pi_row["predicted"] == 0.0)
        assert np.linalg.norm(pi_row["simulated"]) < 0.02 * np.linalg.norm(p_row["simulated"])


def test_broken_conditions_diverge(run):
    res, rows = run
    flip, fast = rows[5], rows[6]
    assert not flip["eigen"] and not flip["thesis"] and flip["diverged"]
    assert fast["eigen"] and fast["thesis"] and not fast["sampled"] and fast["diverged"]
    assert not res.alive[5] and not res.alive[6] and res.alive[:5].all()


def test_thesis_condition_is_sufficient_not_necessary(run):
    """Camera model turned by 35 degrees, D_c = (0.25, 4, 0.25): K'K_pD_c has an
    indefinite symmetric part (the thesis's test fails) but eigenvalues with
    positive real parts, and the loop converges to the predicted error."""
    res, rows = run
    yaw = rows[7]
    assert not yaw["thesis"] and yaw["eigen"] and yaw["sampled"] and res.alive[7]
    assert np.allclose(yaw["simulated"], yaw["predicted"], rtol=0.0,
                       atol=0.01 * np.linalg.norm(yaw["predicted"]))
    assert all(not r["diverged"] and r["sampled"] for r in rows[:5])


def test_unsettled_runs_are_marked(run):
    """K_p = 0.05/s, D_c = (1.2, 0.8, 1): after 1.35 s the slowest mode (0.04/s)
    still holds e^-lt = 95 % of the start error, the simulation is far from the
    steady-state prediction, and the table says so; the P rows at 10/s have
    decayed (transient < 1e-3).  PI with the same D_c: per axis
    s^2 + 10 d s + 25 d, the norm of the error block of exp(A t) (scipy)."""
    res, rows = run
    slow = rows[8]
    assert slow["eigen"] and not slow["diverged"]
    assert slow["transient"] == pytest.approx(np.exp(-0.05 * 0.8 * (res.t[int(0.9 * res.t.size)]
                                                                    - res.t[0])), rel=1e-6)
    assert np.linalg.norm(slow["simulated"] - slow["predicted"]) > 0.5 * np.linalg.norm(
        slow["predicted"])
    assert "**not settled**" in format_rows([slow])
    for r in rows[0], rows[2], rows[4]:
        assert r["transient"] < 1e-3, r["case"]
        assert "not settled" not in format_rows([r])
    import scipy.linalg
    t0 = res.t[int(0.9 * res.t.size)] - res.t[0]
    d = np.diag([1.2, 0.8, 1.0])
    block = np.block([[np.zeros((3, 3)), np.eye(3)], [-25.0 * d, -10.0 * d]])
    want = np.linalg.norm(scipy.linalg.expm(block * t0)[-3:, -3:], 2)
    assert rows[1]["transient"] == pytest.approx(want, rel=1e-6)
    assert format_rows([rows[5]]).endswith("| - |")   # diverged: no transient to speak of


def test_transient_is_the_norm_of_the_state_transition():
    """Analysis.transient against scipy's expm (an independent implementation):
    the PI block per axis s^2 + K_p s + K_i, critically damped (K_p = 10,
    K_i = 25, a defective double root) and overdamped (K_i = 21); a non-normal
    P loop.  The error part of exp(A t) is what is left of a start error."""
    import scipy.linalg

    from deltagen.control.robustness import Analysis, expm
    eye, zero = np.eye(3), np.zeros((3, 3))
    rng = np.random.default_rng(4)
    skew = np.array([[2.0, 30.0, 0.0], [0.0, 3.0, 0.0], [0.0, 0.0, 4.0]])
    loops = [np.block([[zero, eye], [-ki * eye, -10.0 * eye]]) for ki in (25.0, 21.0)]
    for a in loops + [-skew, -(2.0 * eye + rng.normal(size=(3, 3)))]:
        for t in (0.05, 0.5, 2.0):
            want = np.linalg.norm(scipy.linalg.expm(a * t)[-3:, -3:], 2)
            got = Analysis(True, True, True, np.zeros(3), a).transient(t)
            assert got == pytest.approx(want, rel=1e-12), (a[-1], t)
        assert np.allclose(expm(a * 2.0), scipy.linalg.expm(a * 2.0), rtol=1e-12, atol=1e-15)
    crit = Analysis(True, True, True, np.zeros(3), loops[0])
    assert crit.transient(1.0) > np.exp(-5.0)       # the double root decays slower than e^-5t


def test_k_prime_is_identity_without_model_errors(run, model):
    res, _ = run
    sim = res.sim
    exact = TaskCase("p-cart", GAINS, Estimates(), "exact")
    kk = k_prime(sim, exact, res.q[0, -1], res.x[0, -1])
    assert np.allclose(kk, np.eye(3), atol=1e-10)
    an = analyse(sim, exact, kk, np.array([0.2, 0.1, 0.0]))
    assert np.allclose(an.predicted, 0.0, atol=1e-12)


def test_sweep_contains_breaking_cases():
    sim = TaskSim(RobotParams(*RL5), conveyor((0, 0, -0.9), (0.1, 0, 0)), CAMERA)
    cases = sweep_cases(sim)
    assert {c.law for c in cases} == {"p-cart", "pi-cart", "p-sensor", "pi-sensor"}
    assert sum(np.any(np.asarray(c.est.d_c) < 0) for c in cases) == 4
    assert sum(c.est.camera is not None and c.est.camera.yaw != 0.0 for c in cases) == 2


def test_bad_task_inputs_name_the_field():
    with pytest.raises(ValueError, match="law = 'pd-cart'"):
        TaskCase("pd-cart")
    with pytest.raises(ValueError, match="kp"):
        TaskGains(kp=(-1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match="duration = 0"):
        TaskSim(RobotParams(*RL5), conveyor((0, 0, -0.9), (0.1, 0, 0)), CAMERA, duration=0)


def test_cli_simulate_thesis_and_bad_input(capsys):
    from deltagen.cli.app import main

    assert main(["simulate", "--controller", "p-cart", "--controller", "pi-cart",
                 "--duration", "0.4", "--dc", "1.2,0.8,1"]) == 0
    out = capsys.readouterr().out
    assert out.count("| p-cart |") == 1 and out.count("| pi-cart |") == 1
    assert main(["simulate", "--controller", "p-cart", "--dc", "1,2"]) == 2
    assert "--dc = '1,2'" in capsys.readouterr().err
    assert main(["simulate", "--controller", "p-cart", "--param-error", "l_q=2"]) == 2
    assert "unknown field 'l_q'" in capsys.readouterr().err


def test_cli_figure_mass_matrix(tmp_path, capsys):
    from deltagen.cli.app import main

    out = tmp_path / "m.png"
    assert main(["figure", "mass-matrix", "--grid", "8", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "diagonal max/min" in capsys.readouterr().out


def test_velocity_lag_shifts_the_p_steady_state_by_its_bound(model):
    """A first-order inner velocity loop (T_v = 20 ms) breaks theta-dot = u: the
    joints lag their command by about T_v q-ddot, so the plate's velocity is
    short by about T_v J q-ddot = -T_v Jdot q-dot on a straight conveyor, which
    the P loop turns into an extra steady error of at most
    T_v |Jdot q-dot| / min(K_p D_c).  Measure it against that bound."""
    robot = RobotParams(*RL5)
    target = conveyor((-0.15, -0.07, -0.9), (0.2, 0.1, 0.0))
    case = [TaskCase("p-cart", GAINS, Estimates((1.2, 0.8, 1.0)), "dc")]
    runs = [simulate(TaskSim(robot, target, CAMERA, duration=1.5, start_offset=(0.0, 0.0, 0.0),
                             velocity_lag=lag), case) for lag in (0.0, 0.02)]
    ideal, lagged = (compare(r)[0] for r in runs)
    q, x = runs[1].q[0], runs[1].x[0]
    qd = (q[-1] - q[-2]) / 1e-3
    bound = 0.02 * np.linalg.norm(model.jdot_qdot(RL5, q[-1], x[-1], qd)) / (10.0 * 0.8)
    shift = 1e-3 * np.linalg.norm(lagged["simulated"] - ideal["simulated"])  # m
    assert 0.0 < shift <= bound
    assert np.linalg.norm(ideal["simulated"] - ideal["predicted"]) < 0.01 * np.linalg.norm(
        ideal["predicted"])


@pytest.mark.parametrize("args, message", [
    (["simulate", "--controller", "p-cart", "--duration", "0"],
     "--duration = 0.0 s: must be finite and > 0"),
    (["figure", "robustness", "--duration", "0"], "--duration = 0.0 s: must be finite and > 0"),
    (["simulate", "--controller", "p-cart", "--duration", "1e7"],
     "1e+10 control steps, more than the limit of 100000"),
    (["simulate", "--controller", "p-cart", "--kp", "0"], "--kp = 0.0 1/s: must be finite and > 0"),
    (["simulate", "--controller", "pi-cart", "--ki", "-1"], "--ki = -1.0 1/s^2: must be"),
    (["simulate", "--controller", "p-cart", "--dc", "0,0,0"],
     "--dc = '0,0,0': every entry must be nonzero"),
])
def test_cli_thesis_options_are_checked_before_the_run(capsys, args, message):
    from deltagen.cli.app import main

    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err, err


def test_thesis_sim_names_a_zero_duration_and_a_singular_gain_predicts_no_steady_state():
    from deltagen.control.experiments import thesis_sim

    with pytest.raises(ValueError, match=r"duration = 0\.0 s: must be finite and > 0"):
        thesis_sim(RobotParams(*RL5), duration=0.0)
    sim = TaskSim(RobotParams(*RL5), conveyor((0, 0, -0.9), (0.1, 0, 0)), CAMERA)
    case = TaskCase("p-cart", TaskGains(kp=(0.0,) * 3, ki=(0.0,) * 3), Estimates((1, 1, 1)))
    ans = analyse(sim, case, np.eye(3), np.array([0.1, 0.0, 0.0]))  # was: LinAlgError
    assert not ans.eigen_condition and np.all(np.isinf(ans.predicted))


def test_figure_robustness_honours_rate(tmp_path):
    """--rate sets the control period of the sweep behind the figure (it was
    ignored, so both runs printed the same table)."""
    import subprocess
    import sys

    outs = []
    for rate in ("1000", "250"):
        res = subprocess.run([sys.executable, "-m", "deltagen", "figure", "robustness",
                              "--duration", "0.3", "--rate", rate,
                              "--out", str(tmp_path / f"r{rate}.png")],
                             capture_output=True, text=True, check=True, timeout=300)
        outs.append([line for line in res.stdout.splitlines() if line.startswith("| p-cart")])
    assert len(outs[0]) == len(outs[1]) > 3
    assert outs[0] != outs[1]
