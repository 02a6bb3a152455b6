"""The built robot's effects on the Fig. 6 factor (PD's RMS joint error over the
dynamic feedforward's), in the directions the loop analysis predicts, on a short
fast move (lumped plant, +0.5 kg unknown); and the sensitivity tables of
docs/control.md, rerun on their cheapest rows."""

from __future__ import annotations

import re
from dataclasses import replace

import pytest

from conftest import ROBOT_BY_NAME, ROOT
from deltagen.control.experiments import TrackingSetup, run_tracking
from deltagen.control.loop import JointLoop, margins
from deltagen.control.plant import PlantConfig
from deltagen.control.trajectories import straight_line
from deltagen.description.limits import load_gearbox
from deltagen.description.params import RobotParams, preset_path

RL5 = RobotParams(*ROBOT_BY_NAME["autonox_rl5"])
MOVE = straight_line((-0.12, 0.0, -0.9), (0.12, 0.05, -0.88), 0.2)
BASE = TrackingSetup(RL5, cycle_time=0.25, cycles=1, plant_model="delta_model",
                     kinds=("pd", "ff-dyn-shift"), plant=PlantConfig(noise_std=2e-6, seed=7))


def _rms(setup):
    return {r["controller"]: r["rms_joint_mrad"] for r in run_tracking(setup, MOVE).table}


@pytest.fixture(scope="module")
def base():
    return _rms(BASE)


def test_a_tick_of_delay_lowers_the_phase_margin_and_raises_every_error(base):
    """Analysis: the delay costs w_c dt of phase margin.  Simulation: PD's error
    rises a little, the feedforward's (now late by a tick it does not know) much
    more, so the factor drops; advancing the feedforward by T_m + dt takes the
    late tick back (the error returns to the undelayed one)."""
    assert margins(JointLoop(delay=1)).phase_margin < margins(JointLoop()).phase_margin - 4.0
    late = _rms(replace(BASE, plant=replace(BASE.plant, delay=1)))
    assert late["pd"] > base["pd"]
    assert late["ff-dyn-shift"] / base["ff-dyn-shift"] > 1.1 * late["pd"] / base["pd"]
    shifted = _rms(replace(BASE, plant=replace(BASE.plant, delay=1), phase_shift=3e-3))
    assert shifted["ff-dyn-shift"] < 0.9 * late["ff-dyn-shift"]
    assert shifted["ff-dyn-shift"] < 1.03 * base["ff-dyn-shift"]  # measured: 1.009 x


def test_gearbox_compliance_behind_the_motor_encoder_lowers_the_factor(base):
    """The controllers hold the motor side on the reference; the arm lags it by the
    spring's deflection tau_s / k, which no controller here models: a joint error
    of the torque's size over k, large for the feedforward laws' small errors."""
    gb = load_gearbox(preset_path("autonox_rl5"))
    soft = _rms(replace(BASE, plant=replace(BASE.plant, gearbox=gb)))
    assert soft["ff-dyn-shift"] > 2.0 * base["ff-dyn-shift"]
    assert soft["pd"] / soft["ff-dyn-shift"] < 0.5 * base["pd"] / base["ff-dyn-shift"]
    # that deflection explains it: advancing the motor reference by it takes it back
    # (measured: 2.96 -> 0.975 mrad, rigid 0.890)
    comp = _rms(replace(BASE, plant=replace(BASE.plant, gearbox=gb), gear_compensation=True))
    assert comp["ff-dyn-shift"] < 1.15 * base["ff-dyn-shift"]
    assert comp["pd"] == soft["pd"]  # the PD has no feedforward torque to deflect by


def test_deflection_compensation_needs_a_gearbox_and_a_feedforward():
    from deltagen.control.controllers import CodoureyConfig

    with pytest.raises(ValueError, match="TrackingSetup.gear_compensation: the plant has no"):
        replace(BASE, gear_compensation=True)
    with pytest.raises(ValueError, match="pd has no feedforward torque"):
        CodoureyConfig(kind="pd", gear_stiffness=3e4)
    with pytest.raises(ValueError, match=r"gear_stiffness = -1\.0 N m/rad"):
        CodoureyConfig(gear_stiffness=-1.0)


# ------------------------------------------------------------------ the tables of docs/control.md
CONTROL_MD = ROOT / "docs" / "control.md"


def _doc_row(cell: str) -> list[str]:
    """The cells of the docs/control.md table row whose first or second cell is ``cell``."""
    for line in CONTROL_MD.read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("|") and cell in cells[:2]:
            return cells
    raise AssertionError(f"no row {cell!r} in {CONTROL_MD}")


def _simulated_factors(capsys, args) -> tuple[float, float]:
    """PD / ff-dyn and PD / ff-dyn-shift printed by ``deltagen simulate ARGS``."""
    from deltagen.cli import main

    assert main(["simulate", "--controller", "pd", "--controller", "ff-dyn", "--controller",
                 "ff-dyn-shift", *args]) == 0
    rows = {line.split("|")[1].strip(): float(line.split("|")[-2])
            for line in capsys.readouterr().out.splitlines() if line.startswith("| ff-dyn")}
    return rows["ff-dyn"], rows["ff-dyn-shift"]


@pytest.mark.parametrize("cell, args", [
    ("lumped plant, +0.5 kg (`--plant-model delta_model`)", ["--plant-model", "delta_model"]),
    ("`--delay 1`", ["--delay", "1"]),
])
def test_the_documented_factors_are_reproduced(capsys, cell, args):
    """Two rows of the sensitivity tables (the existing one and the built-robot
    one), rerun with their options: the printed factors to the documented digit."""
    cells = _doc_row(cell)
    documented = tuple(float(re.sub(r"[*]", "", c)) for c in cells[-2:])
    simulated = _simulated_factors(capsys, args)
    assert simulated == pytest.approx(documented, abs=0.051), (cell, simulated, documented)
