"""The command line: every option takes effect or is refused (exit 2, naming the
option), one rule for where output goes, ``check``'s coverage and verdict."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from deltagen.cli import main


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("args, message", [
    # options of the half of simulate that does not run
    (["simulate", "--dc", "1,2"], r"--dc: only the task-space laws .* use it, and --controller "
                                  r"chose none of them: add e\.g\. --controller p-cart"),
    (["simulate", "--sweep"], r"--sweep: only the task-space laws"),
    (["simulate", "--controller", "p-cart", "--omega", "30", "--noise", "0"],
     r"--omega, --noise: only Codourey's controllers \(pd, ff-const, ff-dyn, ff-dyn-shift\) "
     r"use it"),
    (["simulate", "--controller", "pd", "--phase-shift", "0.003"],
     r"--phase-shift: only ff-dyn-shift uses it"),
    (["simulate", "--controller", "ff-dyn", "--gravity"], r"--gravity: only pd and ff-const"),
    (["simulate", "--controller", "p-cart", "--sweep", "--kp", "3"],
     r"--kp: --sweep sets its own, case by case"),
    (["simulate", "--controller", "p-cart", "--sweep", "--param-error", "l_a=1.1"],
     r"--param-error: --sweep sets its own"),
    (["figure", "mass-matrix", "--omega", "3", "--sweep"],
     r"--omega, --sweep: not used by `figure mass-matrix`, which takes --robot, --preset, "
     r"--out, --grid"),
    (["figure", "robustness", "--grid", "5"], r"--grid: not used by `figure robustness`"),
    # conflicting options
    (["check", "--preset", "clavel_delta", "--robot", "robots/x.toml"],
     r"--robot and --preset both given: a robot comes from a file or a preset; give one"),
    (["simulate", "--preset", "clavel_delta", "--robot", "x.toml"], r"--robot and --preset"),
    # --param-error, now read by every controller
    (["simulate", "--param-error", "l_q=1.1"], r"--param-error = 'l_q=1\.1': unknown field "
                                               r"'l_q'; fields are r_a, r_b"),
    (["simulate", "--param-error", "l_a=0"], r"factor of l_a 0\.0 must be finite and > 0"),
    (["simulate", "--param-error", "l_a=1,l_a=2"], r"l_a given twice"),
    (["simulate", "--param-error", "m_payload=2"],
     r"m_payload is 0 on this robot, a factor changes nothing; for an unknown payload use "
     r"--payload-error"),
    # values the simulation's classes used to refuse in their own names
    (["simulate", "--payload-error", "-1"], r"^deltagen: error: --payload-error = -1\.0 kg: "
                                            r"must be finite and >= 0"),
    (["simulate", "--noise", "-1"], r"^deltagen: error: --noise = -1\.0 rad"),
    (["simulate", "--motor-lag", "-1"], r"^deltagen: error: --motor-lag = -1\.0 s"),
    (["simulate", "--tau-max", "0"], r"^deltagen: error: --tau-max = 0\.0 N m: must be > 0"),
    (["simulate", "--phase-shift", "-1"], r"^deltagen: error: --phase-shift = -1\.0 s"),
    (["simulate", "--omega", "0"], r"^deltagen: error: --omega = 0\.0 rad/s"),
    (["simulate", "--zeta", "-1"], r"^deltagen: error: --zeta = -1\.0"),
    (["simulate", "--encoder-counts", "0"], r"--encoder-counts = 0: must be an integer >= 1"),
    (["simulate", "--controller", "p-cart", "--conveyor-speed", "-1"],
     r"^deltagen: error: --conveyor-speed = -1\.0 m/s"),
])
def test_an_option_that_would_change_nothing_or_is_out_of_range_is_refused(capsys, args,
                                                                           message):
    assert main(args) == 2
    err = _one_line_error(capsys)
    assert re.search(message, err), err
    assert not re.search(r"TrackingSetup|PlantConfig|PDGains|CodoureyConfig|TaskSim", err), err


def test_param_error_is_honoured_by_codoureys_controllers(capsys):
    """The controllers' own robot is the scaled one, the plant's the true one: the
    plate error grows (l_a 5 % off); the header says so."""
    base = ["simulate", "--controller", "ff-dyn", "--cycle-time", "0.3", "--cycles", "1",
            "--plant-model", "delta_model"]

    def plate_rms(extra):
        assert main(base + extra) == 0
        out = capsys.readouterr().out
        row = next(r for r in out.splitlines() if r.startswith("| ff-dyn |"))
        return float(row.split("|")[4]), out

    exact, _ = plate_rms([])
    wrong, out = plate_rms(["--param-error", "l_a=1.05"])
    assert "controller parameters scaled by l_a=1.05" in out
    assert wrong > 3 * exact, (exact, wrong)
