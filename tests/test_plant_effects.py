"""The plant's friction, gearbox compliance and computation delay
(deltagen.control.plant, deltagen.control.friction, deltagen.description.limits)."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROBOT_BY_NAME
from deltagen.control.friction import FrictionConfig
from deltagen.control.plant import Plant, PlantConfig, link_params
from deltagen.description.limits import GearboxCompliance

RL5 = ROBOT_BY_NAME["autonox_rl5"]
RL5_NO_G = tuple(RL5[:11]) + (0.0,)
Q0 = np.array([[0.3, 0.5, 0.4]])
FRICTION = FrictionConfig(viscous=2.0, coulomb=4.0, stribeck=2.0)


def _todays_plant(model, p, cfg, q, qd, tau, cmds):
    """The plant before friction, gearbox and delay, written out: RK4 on
    (q, qd, tau) with qd-dot = forward_dynamics, tau-dot = (cmd - tau) / T_m."""
    h = cfg.dt / cfg.substeps

    def f(y, c):
        return y[1], model.forward_dynamics(p, y[0], y[1], y[2]), (c - y[2]) / cfg.motor_lag

    y = (q, qd, tau)
    for c in cmds:
        for _ in range(cfg.substeps):
            k1 = f(y, c)
            k2 = f([a + 0.5 * h * b for a, b in zip(y, k1)], c)
            k3 = f([a + 0.5 * h * b for a, b in zip(y, k2)], c)
            k4 = f([a + h * b for a, b in zip(y, k3)], c)
            y = [a + h / 6 * (b1 + 2 * b2 + 2 * b3 + b4) for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4)]
    return y


def _commands(tau0, n):
    t = np.arange(n)[:, None, None] * 1e-3
    return tau0 + np.array([30.0, -20.0, 10.0]) * np.sin(40.0 * t)


def test_effects_off_is_todays_plant_to_round_off(model):
    cfg = PlantConfig(encoder_counts=0, friction=FrictionConfig(), gearbox=None, delay=0)
    plant = Plant(model, RL5, cfg, Q0, np.zeros((1, 3)))
    tau0 = plant.hold_torque().copy()
    cmds = _commands(tau0, 60)
    for c in cmds:
        plant.step(c)
    q, qd, tau = _todays_plant(model, RL5, cfg, Q0, np.zeros((1, 3)), tau0, cmds)
    assert np.max(np.abs(plant.q - q)) <= 1e-14 * (1 + np.max(np.abs(q)))
    assert np.max(np.abs(plant.qd - qd)) <= 1e-12
    assert np.max(np.abs(plant.q - Q0)) > 1e-2  # it moved


def _rigid_vs_stiff(model, k, n=30):
    """Largest |q_rigid - q_compliant| over n ticks, gearbox of stiffness k (critically
    damped on J_m), the same commands."""
    j_m = RL5[9]
    gb = GearboxCompliance((k,) * 3, (2.0 * np.sqrt(k * j_m),) * 3)
    rigid = Plant(model, RL5, PlantConfig(encoder_counts=0), Q0, np.zeros((1, 3)))
    stiff = Plant(model, RL5, PlantConfig(encoder_counts=0, gearbox=gb, substeps=8), Q0,
                  np.zeros((1, 3)))
    tau0 = rigid.hold_torque().copy()
    stiff.hold_torque()
    worst = 0.0
    for c in _commands(tau0, n):
        rigid.step(c)
        stiff.step(c)
        worst = max(worst, float(np.max(np.abs(rigid.q - stiff.q))))
    return worst


def test_a_stiff_gearbox_approaches_the_rigid_plant(model):
    """The compliant plant's deviation from the rigid one falls about like 1/k
    (measured: 4.5e-5 rad at k = 1e5 N m/rad, 5.0e-6 at 1e6)."""
    e5, e6 = _rigid_vs_stiff(model, 1e5), _rigid_vs_stiff(model, 1e6)
    assert e6 < 1e-5
    assert 5.0 < e5 / e6 < 15.0


def _kinetic(model, p, plant):
    x = model.fk(p, plant.q)
    e = 0.5 * np.einsum("bi,bij,bj->b", plant.qd, model.mass_matrix(p, plant.q, x), plant.qd)
    return e


@pytest.mark.parametrize("friction", [FrictionConfig(), FRICTION], ids=["none", "friction"])
def test_rigid_energy_balance_with_the_friction_power(model, friction):
    """g = 0, constant torque tau (no lag): T(t) - T(0) = tau . (q(t) - q(0)) - W_f(t)."""
    cfg = PlantConfig(encoder_counts=0, motor_lag=0.0, friction=friction, substeps=8)
    plant = Plant(model, RL5_NO_G, cfg, Q0, np.array([[1.5, -1.0, 0.5]]))
    e0, tau = _kinetic(model, RL5_NO_G, plant), np.array([[6.0, -3.0, 2.0]])
    for _ in range(150):
        plant.step(tau)
    work = float(np.sum(tau * (plant.q - Q0)))
    balance = _kinetic(model, RL5_NO_G, plant) - e0 - work + plant.friction_energy
    assert abs(float(balance[0])) < 1e-12 * float(e0[0])  # measured: 1e-15
    if friction.active:
        assert plant.friction_energy[0] > 0.05 * e0[0]  # friction did take energy out
    else:
        assert plant.friction_energy[0] == 0.0


def test_two_mass_energy_balance_with_friction_and_damping(model):
    """g = 0, no torque: T_link + T_motor + V_spring + W_f + W_d is constant."""
    gb = GearboxCompliance((2e4,) * 3, (30.0,) * 3)
    cfg = PlantConfig(encoder_counts=0, motor_lag=0.0, friction=FRICTION, gearbox=gb,
                      substeps=8)
    plant = Plant(model, RL5_NO_G, cfg, Q0, np.array([[1.0, -0.5, 0.2]]))
    plant.theta = plant.q + 0.01

    def energy():
        p_l = link_params(RL5_NO_G)
        spring = 0.5 * np.sum(np.asarray(gb.stiffness) * (plant.theta - plant.q) ** 2)
        motor = 0.5 * RL5[9] * np.sum(plant.theta_d ** 2)
        return float(_kinetic(model, p_l, plant)[0] + motor + spring)

    e0 = energy()
    for _ in range(100):
        plant.step(np.zeros((1, 3)))
    lost = float(plant.friction_energy[0] + plant.damping_energy[0])
    assert abs(energy() + lost - e0) < 1e-7 * e0  # measured: 2.4e-8 (RK4 on the stiff drive)
    assert plant.friction_energy[0] > 0.01 * e0 and plant.damping_energy[0] > 0.01 * e0


def test_two_mass_natural_frequency(model):
    """At the centre of the workspace M_l is circulant, (1, 1, 1) a mode of it with
    J_l = sum of a row; with g = 0 and no damping that mode of the two-mass drive
    oscillates at sqrt(k (1/J_m + 1/J_l))."""
    k = 2e4
    q0 = np.full((1, 3), 0.6)
    p_l = link_params(RL5_NO_G)
    j_l = float(np.sum(model.mass_matrix(p_l, q0, model.fk(p_l, q0))[0, 0]))
    predicted = np.sqrt(k * (1.0 / RL5[9] + 1.0 / j_l))
    cfg = PlantConfig(encoder_counts=0, motor_lag=0.0, dt=1e-4, substeps=1,
                      gearbox=GearboxCompliance((k,) * 3, (0.0,) * 3))
    plant = Plant(model, RL5_NO_G, cfg, q0, np.zeros((1, 3)))
    plant.theta = q0 + 1e-5
    n = 2000
    defl = np.empty(n)
    for i in range(n):
        plant.step(np.zeros((1, 3)))
        defl[i] = plant.theta[0, 0] - plant.q[0, 0]
    t = (np.arange(n) + 1) * cfg.dt
    s = np.flatnonzero(np.sign(defl[1:]) != np.sign(defl[:-1]))
    cross = t[s] - defl[s] * cfg.dt / (defl[s + 1] - defl[s])  # linear interpolation
    measured = np.pi * (len(cross) - 1) / (cross[-1] - cross[0])
    assert len(cross) > 10
    assert measured == pytest.approx(predicted, rel=1e-5)  # measured: 2.3e-7
    # and not the rigid-link or motor-alone frequencies
    assert abs(measured - np.sqrt(k / RL5[9])) > 0.05 * predicted


def test_one_tick_delay_applies_the_previous_command(model):
    cfg = PlantConfig(encoder_counts=0)
    now = Plant(model, RL5, cfg, Q0, np.zeros((1, 3)))
    late = Plant(model, RL5, PlantConfig(encoder_counts=0, delay=1), Q0, np.zeros((1, 3)))
    tau0 = now.hold_torque().copy()
    late.hold_torque()
    cmds = _commands(tau0, 20)
    now.step(tau0)                     # the torque held at the start, then c0, c1, ...
    for c in cmds[:-1]:
        now.step(c)
    for c in cmds:
        late.step(c)
    assert np.array_equal(now.q, late.q) and np.array_equal(now.tau, late.tau)


def test_encoder_reads_the_motor_side_with_a_gearbox(model):
    gb = GearboxCompliance((2e4,) * 3, (30.0,) * 3)
    plant = Plant(model, RL5, PlantConfig(encoder_counts=0, gearbox=gb), Q0, np.zeros((1, 3)))
    tau = plant.hold_torque()
    assert np.allclose(plant.theta - plant.q, tau / 2e4, rtol=1e-12)
    q_m, _ = plant.measure()
    assert np.array_equal(q_m, plant.theta)
    link = Plant(model, RL5, PlantConfig(encoder_counts=0, gearbox=gb, encoder="link"), Q0,
                 np.zeros((1, 3)))
    link.hold_torque()
    assert np.array_equal(link.measure()[0], link.q)
    for _ in range(30):       # the deflected spring holds the robot at rest
        plant.step(tau)
    assert np.max(np.abs(plant.q - Q0)) < 1e-9


def test_friction_opposes_motion_and_is_smooth():
    f = FRICTION
    v = np.linspace(-1.0, 1.0, 2001)
    tf = f.torque(v)
    assert np.all(v * tf >= 0.0)
    assert f.torque(np.array(1e3 * f.smoothing)) == pytest.approx(
        f.viscous * 1e3 * f.smoothing + f.coulomb, rel=1e-6)
    assert f.torque(np.array(0.03)) > f.torque(np.array(0.3)) > f.coulomb  # the Stribeck dip
    assert np.max(np.abs(np.diff(tf) / np.diff(v))) <= f.slope * 1.0001


@pytest.mark.parametrize("cfg, words", [
    (dict(friction=FrictionConfig(coulomb=50.0, smoothing=1e-5)), "friction.smoothing"),
    (dict(gearbox=GearboxCompliance((1e9,) * 3, (0.0,) * 3)), "need substeps >= "),
])
def test_too_stiff_for_the_step_is_refused(model, cfg, words):
    with pytest.raises(ValueError, match=words):
        Plant(model, RL5, PlantConfig(**cfg), Q0, np.zeros((1, 3)))


@pytest.mark.parametrize("kwargs, words", [
    (dict(coulomb=-1.0), "FrictionConfig.coulomb = -1.0 N m"),
    (dict(smoothing=0.0), "FrictionConfig.smoothing = 0.0"),
])
def test_bad_friction_names_the_field(kwargs, words):
    with pytest.raises(ValueError, match=words):
        FrictionConfig(**kwargs)


def test_bad_plant_options_name_the_field():
    with pytest.raises(ValueError, match="PlantConfig.delay = -1"):
        PlantConfig(delay=-1)
    with pytest.raises(ValueError, match="PlantConfig.encoder = 'arm'"):
        PlantConfig(encoder="arm")


# ------------------------------------------------------------------ the CLI options
def test_cli_simulate_runs_the_built_robot_plant(capsys):
    from deltagen.cli import main

    assert main(["simulate", "--controller", "pd", "--cycle-time", "0.3", "--cycles", "1",
                 "--plant-model", "delta_model", "--friction", "viscous=2,coulomb=4",
                 "--gearbox", "--delay", "1", "--substeps", "4"]) == 0
    out = capsys.readouterr().out
    assert ("plant: friction f_v 2 N m s/rad, f_c 4 N m, gearbox k 30000 N m/rad, d 10 N m "
            "s/rad, encoder on the motor, delay 1 tick") in out


@pytest.mark.parametrize("args, message", [
    (["--friction", "viscous=2,sticky=1"], r"--friction = 'viscous=2,sticky=1': unknown field "
                                           r"'sticky'; fields are viscous, coulomb"),
    (["--friction", "coulomb=-3"], r"--friction = 'coulomb=-3': FrictionConfig\.coulomb = -3\.0 "
                                   r"N m: must be finite and >= 0"),
    (["--friction", "coulomb=4,coulomb=5"], r"coulomb given twice"),
    (["--gear-stiffness", "1e4"], r"--gear-stiffness and --gear-damping go together"),
    (["--gear-stiffness", "-1", "--gear-damping", "1"], r"--gear-stiffness = -1\.0 N m/rad"),
    (["--encoder", "link"], r"--encoder = 'link': only a gearbox"),
    (["--gearbox", "--preset", "clavel_delta"], r"--gearbox: .*clavel_delta\.toml: no "
                                                r"\[gearbox\] table"),
    (["--delay", "-1"], r"--delay = -1: must be an integer >= 0"),
    (["--substeps", "0"], r"--substeps = 0: must be an integer >= 1"),
    (["--friction-comp", "viscous=x"], r"--friction-comp = 'viscous=x': viscous = 'x' is not a "
                                       r"number"),
    (["--friction-comp", "viscous=1"], r"--friction-comp: only the feedforward laws"),
    (["--plain", "ff-dyn"], r"--plain = 'ff-dyn': not among the controllers run \(pd\)"),
    (["--plain", "pd", "--no-decouple"], r"--plain: with --no-decouple every controller"),
    (["--gear-comp"], r"--gear-comp: the plant has no gearbox"),
])
def test_cli_refuses_bad_plant_options_naming_them(capsys, args, message):
    import re

    from deltagen.cli import main

    assert main(["simulate", "--controller", "pd", "--cycles", "1", *args]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err), err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_gearbox_table_of_a_robot_file(tmp_path):
    from deltagen.description.limits import load_gearbox
    from deltagen.description.params import RobotDescriptionError, load_robot, preset_path

    base = preset_path("hobby_delta").read_text(encoding="utf-8")
    good = tmp_path / "good.toml"
    good.write_text(base + '\n[gearbox]\nstiffness = [500, 600, 700]\ndamping = [0.1, 0.1, 0.2]\n'
                    'source = "test"\n', encoding="utf-8")
    load_robot(good)  # the table is allowed beside [params]
    assert load_gearbox(good).stiffness == (500.0, 600.0, 700.0)
    for body, words in [("stiffness = [500, 600, 700]\nsource = 'x'\n", r"missing key\(s\) damping"),
                        ("stiffness = [500, 0, 700]\ndamping = [0, 0, 0]\nsource = 'x'\n",
                         r"stiffness = \[500\.0, 0\.0, 700\.0\] N m/rad: every entry must be "
                         r"finite and > 0"),
                        ("stiffness = [1, 1, 1]\ndamping = [0, -1, 0]\nsource = 'x'\nratio = 3\n",
                         r"unknown key\(s\) ratio")]:
        bad = tmp_path / "bad.toml"
        bad.write_text(base + "\n[gearbox]\n" + body, encoding="utf-8")
        with pytest.raises(RobotDescriptionError, match=r"bad\.toml: .*" + words):
            load_gearbox(bad)
