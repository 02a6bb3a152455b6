"""The command line: every option takes effect or is refused (exit 2, naming the
option), one rule for where output goes, ``check``'s coverage and verdict."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

from deltagen.cli.app import main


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
    (["simulate", "--controller", "pd", "--param-error", "l_b=0.1"],
     r"--param-error = 'l_b=0\.1': the controllers' robot cannot follow the task: reference "
     r"at t = 0\.0000 s"),
    (["simulate", "--controller", "p-cart", "--param-error", "l_b=0.1"],
     r"--param-error = 'l_b=0\.1': the controllers' robot cannot follow the task"),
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


def test_help_lists_every_command_with_a_line_each():
    from deltagen.cli.app import _build

    ap, commands = _build()
    text = ap.format_help()
    for name in commands:
        line = next((ln for ln in text.splitlines() if ln.strip().startswith(name + " ")), "")
        assert len(line.split()) > 2, f"{name}: no one-line description in --help"
    assert "deltagen-out" in text and "Command line of deltagen: generate" not in text


# ---------------------------------------------------------------- where output goes
def test_without_out_a_command_writes_into_deltagen_out_of_the_current_folder(tmp_path):
    """Run from another folder, `figure` writes ./deltagen-out/ there (it wrote into
    the repository's docs/figures) and creates nothing else."""
    res = subprocess.run([sys.executable, "-m", "deltagen", "figure", "mass-matrix", "--grid",
                          "4"], cwd=tmp_path, capture_output=True, text=True, check=True)
    png = tmp_path / "deltagen-out" / "mass-matrix_autonox_rl5.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", res.stdout + res.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["deltagen-out"]
    assert [p.name for p in png.parent.iterdir()] == [png.name]


@pytest.mark.parametrize("args, message", [
    (["workspace", "--grid", "5", "--out", "OUT/ws.png"],
     r"--out = '.*ws\.png': this command writes two figures, so --out must be an existing "
     r"directory, not a file name"),
    (["workspace", "--grid", "5", "--out", "OUT/missing"],
     r"--out = '.*missing': no such directory \(deltagen creates none: make it first\)"),
    (["figure", "mass-matrix", "--grid", "4", "--out", "OUT/missing/m.png"],
     r"folder '.*missing' does not exist \(deltagen creates none"),
    (["figure", "mass-matrix", "--grid", "4", "--out", "OUT/m.pdf"],
     r"--out = '.*m\.pdf': must be a file ending in \.png or an existing directory"),
    (["report", "--out", "OUT/missing/r.md"], r"folder '.*missing' does not exist"),
    (["report", "--out", "OUT/r.png"], r"must be a file ending in \.md"),
    (["lumping", "--figure", "OUT/missing-top/x.png"], r"--figure = .*missing-top/x\.png': "
                                                        r"folder .* does not exist"),
    (["cycle", "--figure", "OUT/c.pdf"],
     r"--figure = '.*c\.pdf': must be a file ending in \.png or an existing directory"),
    (["cycle", "--figure", "OUT/missing/c.png"], r"folder '.*missing' does not exist"),
    (["export-casadi", "--models", "lumped", "--out", "OUT/x.casadi"],
     r"writes one \.casadi file per kernel, so --out must be an existing directory"),
    (["bench", "--quick", "--c-only", "--out", "OUT/results.txt"],
     r"must be a file ending in \.md or an existing directory"),
    (["bench", "--quick", "--c-only", "--no-mujoco", "--out", "OUT"],
     r"--c-only and --no-mujoco both given: --c-only skips MuJoCo already"),
])
def test_out_is_a_file_or_an_existing_directory_and_no_folder_is_created(capsys, tmp_path,
                                                                         args, message):
    args = [a.replace("OUT", str(tmp_path)) for a in args]
    assert main(args) == 2
    assert re.search(message, _one_line_error(capsys))
    assert not list(tmp_path.iterdir())


def test_out_directory_and_out_file(capsys, tmp_path):
    """--out DIR gets the default names, --out FILE.md names the report and its figures."""
    assert main(["workspace", "--grid", "5", "--out", str(tmp_path)]) == 0
    assert {p.name for p in tmp_path.iterdir()} == {"autonox_rl5_workspace_slice.png",
                                                    "autonox_rl5_workspace_3d.png"}
    assert main(["figure", "mass-matrix", "--grid", "4", "--out", str(tmp_path / "m.png")]) == 0
    assert (tmp_path / "m.png").is_file()


def test_check_fails_with_exit_1_and_a_one_line_verdict(tmp_path):
    """A copy of the lumped model's files of generated/ (C double and float, NumPy)
    whose NumPy gravity is 0.1 % off: both C flavours of the gravity kernel fail,
    named on the last line.  (The other models need not be compiled for this: the
    check of all six is test_generation's.)"""
    import shutil

    from deltagen.checking.check import c_compiler
    from deltagen.checking.runtime import GENERATED_DIR

    if c_compiler() is None:
        pytest.skip("no C compiler")
    out = tmp_path / "g"
    for sub, names in (("c", ("delta_common.h", "delta_model.c", "delta_model.h",
                               "deltaf_model.c", "deltaf_model.h")),
                       ("python", ("delta_model.py",))):
        (out / sub).mkdir(parents=True)
        for name in names:
            shutil.copyfile(GENERATED_DIR / sub / name, out / sub / name)
    module = out / "python" / "delta_model.py"
    text = module.read_text()
    good = "    return gravity_with_status(p, q, x)[0]\n"
    assert text.count(good) == 1
    module.write_text(text.replace(good, "    return 1.001 * gravity_with_status(p, q, x)[0]\n"))
    res = subprocess.run([sys.executable, "-m", "deltagen", "check", "--out", str(out)],
                         cwd=tmp_path, capture_output=True, text=True)
    assert res.returncode == 1, res.stdout + res.stderr
    # every C kernel of the two models (double and float), each emitting the kernels of
    # the NumPy module it is checked against
    kernels = 2 * len(re.findall(r"^def \w+_with_status\(", text, re.MULTILINE))
    assert res.stdout.splitlines()[-1] == (
        f"check: FAILED 2 of {kernels + 3} (2 models, {kernels} kernels and 3 "
        "finite-difference checks): delta_gravity, deltaf_gravity")
