"""Wrong parameters in Codourey's controllers (``--param-error``, TrackingSetup.estimate):
every controller uses the estimate, and it moves the errors the way the model says."""

from __future__ import annotations

import functools
from dataclasses import replace

import numpy as np
import pytest

from conftest import ROBOT_BY_NAME
from deltagen.cli.checks import scaled_robot
from deltagen.control.experiments import TrackingSetup, run_tracking
from deltagen.control.plant import PlantConfig
from deltagen.control.trajectories import straight_line
from deltagen.description.params import RobotParams
from deltagen.checking.runtime import generated_model

RL5 = RobotParams(*ROBOT_BY_NAME["autonox_rl5"])
MOVE = straight_line((-0.12, 0.0, -0.9), (0.12, 0.05, -0.88), 0.2)
KINDS = ("pd", "ff-const", "ff-dyn", "ff-dyn-shift")
QUICK = straight_line((-0.05, 0.0, -0.9), (0.05, 0.02, -0.89), 0.08)


def _run(spec: str, payload_error: float = 0.0, decouple: bool = True, robot=RL5,
         gravity: bool = False, move=MOVE, duration: float = 0.25):
    """The four controllers on the lumped plant (no noise), controllers given the
    parameters of ``--param-error spec``; rows by controller."""
    setup = TrackingSetup(robot, cycle_time=duration, cycles=1, payload_error=payload_error,
                          plant=PlantConfig(noise_std=0.0), plant_model="delta_model",
                          decouple=decouple, gravity=gravity, kinds=KINDS,
                          estimate=scaled_robot(RL5, spec) if spec else None)
    res = run_tracking(setup, move)
    return {r["controller"]: r for r in res.table}, res


@pytest.fixture(scope="module")
def exact():
    return _run("")


def _rms(rows, kind, what="rms_joint_mrad"):
    return rows[kind][what]


def test_a_payload_put_into_the_plate_mass_is_the_known_payload():
    """The lumped model sees m_plate and m_payload only through m_nt: a plant with an
    unknown 0.5 kg and controllers told m_plate + 0.5 kg run as if the payload were
    known, every controller; told nothing, the feedforward laws do worse."""
    factor = (RL5.m_plate + 0.5) / RL5.m_plate
    told, _ = _run(f"m_plate={factor!r}", payload_error=0.5)
    known, _ = _run("", robot=replace(RL5, m_payload=0.5))
    blind, _ = _run("", payload_error=0.5)
    for kind in KINDS:
        assert _rms(told, kind) == pytest.approx(_rms(known, kind), rel=1e-6)
    for kind in ("ff-const", "ff-dyn", "ff-dyn-shift"):
        assert _rms(blind, kind) > 1.01 * _rms(known, kind)


def test_a_heavier_believed_plate(exact):
    """m_plate x 1.3 in the controllers: the decoupled PD multiplies its
    acceleration by a larger M, a stiffer loop, so PD's error (mostly gravity, g /
    (M omega^2)) falls; the dynamic feedforward now pushes too hard, so its error
    rises from the exact model's (ff-dyn's error is mostly its missing phase shift)."""
    heavy, _ = _run("m_plate=1.3")
    assert _rms(heavy, "pd") < 0.98 * _rms(exact[0], "pd")
    assert _rms(heavy, "ff-dyn") > 1.3 * _rms(exact[0], "ff-dyn")
    assert _rms(heavy, "ff-dyn-shift") > 3.0 * _rms(exact[0], "ff-dyn-shift")


def test_a_larger_believed_motor_inertia_stiffens_the_plain_pd():
    """Without decoupling the PD output is scaled by diag(I_c) of the estimate:
    i_motor x 1.3 raises I_c, the loop's effective gain, and lowers PD's error; the
    constant-inertia feedforward uses the same I_c and changes too."""
    plain, _ = _run("", decouple=False)
    more, _ = _run("i_motor=1.3", decouple=False)
    assert _rms(more, "pd") < 0.95 * _rms(plain, "pd")
    assert abs(_rms(more, "ff-const") / _rms(plain, "ff-const") - 1.0) > 0.01
    assert _rms(more, "ff-dyn-shift") > 3.0 * _rms(plain, "ff-dyn-shift")


def test_a_wrong_arm_length_is_the_kinematic_error_on_the_plate(exact):
    """l_a x 1.01 in the controllers: they track their own joint reference
    ik(p_hat, X_d) well, so the plate lands where the true robot puts those joints,
    fk(p, ik(p_hat, X_d)): the plate error of the dynamic feedforward is that
    kinematic error (predicted from the kernels alone, without simulation)."""
    rows, res = _run("l_a=1.01")
    model = generated_model("delta_model")
    p_hat = scaled_robot(RL5, "l_a=1.01").as_tuple()
    x_d = MOVE.evaluate(res.t)[0]
    kin = np.linalg.norm(model.fk(RL5.as_tuple(), model.ik(p_hat, x_d)) - x_d, axis=-1)
    predicted = 1e3 * float(np.sqrt(np.mean(kin ** 2)))
    assert predicted > 10 * exact[0]["ff-dyn-shift"]["rms_plate_mm"]
    assert rows["ff-dyn-shift"]["rms_plate_mm"] == pytest.approx(predicted, rel=0.05)


def test_cli_param_error_reaches_codoureys_controllers(capsys):
    """``simulate --param-error`` changes the table of Codourey's controllers (the
    rows of a wrong plate mass are not those of the true one)."""
    from deltagen.cli import main

    tables = []
    for extra in ([], ["--param-error", "m_plate=1.3"]):
        assert main(["simulate", "--controller", "pd", "--controller", "ff-dyn-shift",
                     "--cycle-time", "0.3", "--cycles", "1", "--plant-model", "delta_model",
                     *extra]) == 0
        out = capsys.readouterr().out
        tables.append([line for line in out.splitlines() if line.startswith("| ff-dyn-shift")
                       or line.startswith("| pd")])
    assert "controller parameters scaled by m_plate=1.3" in out
    assert all(a != b for a, b in zip(*tables))


@functools.lru_cache(maxsize=None)
def _quick_base(gravity: bool):
    return _run("", gravity=gravity, move=QUICK, duration=0.1)[0]


@pytest.mark.parametrize("field", [f for f in RL5.__dataclass_fields__ if f != "m_payload"])
def test_every_parameter_reaches_every_controller(field):
    """Each parameter the CLI scales (m_payload is 0 on the RL5, which the CLI
    refuses) changes the run of every controller: none is ignored.  g reaches pd
    and ff-const only through their gravity feedforward (--gravity): M does not
    depend on g."""
    gravity = field == "g"
    short = {"gravity": gravity, "move": QUICK, "duration": 0.1}
    base = _quick_base(gravity)
    rows, _ = _run(f"{field}=1.05", **short)
    for kind in KINDS:
        assert _rms(rows, kind) != pytest.approx(_rms(base, kind), rel=1e-6), (field, kind)
