"""Workspace map, figures, the model report and the CLI commands around them."""

from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pytest

import reference as ref
from deltagen.analysis import figures
from deltagen.analysis import report
from deltagen.analysis import workspace
from deltagen.description.params import load_preset

RL5 = load_preset("autonox_rl5")


@pytest.fixture(scope="module")
def wmap(model):
    return workspace.workspace_map(model, RL5, workspace.WorkspaceGrid(21, 17))


def test_reachable_cells_are_exactly_the_closing_assemblies_below_the_elbows(model, wmap):
    zz, yy, xx = np.meshgrid(wmap.zs, wmap.ys, wmap.xs, indexing="ij")
    x = np.stack([xx, yy, zz], -1)
    q = ref.ik_closed_form(RL5.as_tuple(), x)                  # independent IK
    with np.errstate(invalid="ignore"):
        closes = np.all(np.isfinite(q), axis=-1)
        below = np.linalg.norm(ref.fk_newton(RL5.as_tuple(), np.nan_to_num(q)) - x, axis=-1) < 1e-7
    agree = wmap.reachable == (closes & below)
    # a grid point lands on the boundary with probability zero: every cell must agree
    assert agree.all(), f"{(~agree).sum()} cells differ, e.g. x = {x[~agree][0]}"
    assert wmap.reachable.sum() > 100
    for field in (wmap.serial, wmap.parallel, wmap.inv_cond):
        vals = field[wmap.reachable]
        assert np.all(vals >= 0) and np.all(np.isnan(field[~wmap.reachable]))
    assert np.nanmax(wmap.inv_cond) <= 1 / 3 + 1e-12


def test_summary_is_consistent_with_the_grid(wmap):
    s = wmap.summary()
    assert s["volume_m3"] == pytest.approx(wmap.reachable.sum() * wmap.cell_volume)
    assert s["z_min_m"] < -RL5.l_b < s["z_max_m"]
    assert 0 <= s["near_serial_share"] <= 1 and 0 <= s["near_parallel_share"] <= 1


def test_figures_are_written_deterministically(model, wmap, tmp_path):
    cut = workspace.horizontal_slice(model, RL5, workspace.best_height(wmap), n=41)
    a = figures.workspace_slice_figure(cut, "RL5", tmp_path / "a.png").read_bytes()
    b = figures.workspace_slice_figure(cut, "RL5", tmp_path / "b.png").read_bytes()
    assert a == b and a[:8] == b"\x89PNG\r\n\x1a\n"
    c = figures.workspace_3d_figure(wmap, "RL5", tmp_path / "c.png").read_bytes()
    assert len(c) > 10_000


@pytest.fixture(scope="module")
def rl5_report(tmp_path_factory):
    """The report of the RL5, written once as `report --out page.md`: (its folder, its text)."""
    out = tmp_path_factory.mktemp("report")
    path = report.write_report(RL5, "rl5", out, stem="page")
    assert path == out / "page.md"
    return out, path.read_text()


def test_report_holds_equations_counts_checks_and_figures(rl5_report):
    tmp_path, text = rl5_report
    for needle in ("# Model report: rl5", r"\Phi_i", "J = -S^{-1} D",
                   "| `delta_inverse_dynamics` |", "J vs FD(fk)", "C against NumPy",
                   "(page_workspace_slice.png)", "(page_cycle.png)"):
        assert needle in text, needle
    assert "nan" not in text.lower()
    assert (tmp_path / "page_workspace_3d.png").is_file()
    assert (tmp_path / "page_cycle.png").stat().st_size > 10_000
    worst = [float(row.split("|")[2]) for row in text.splitlines()
             if row.startswith("| J") or row.startswith("| C against")]
    assert worst and max(worst) < 1e-6


def test_report_names_every_joint_angle_in_the_potential_energy(rl5_report):
    """V sums the three arms' heights: sin q_1 + sin q_2 + sin q_3 (it printed
    q_1, q_{1}, q_{2}: only the first angle had its 1-based name)."""
    v_line = next(line for line in rl5_report[1].splitlines() if line.startswith("$$ V ="))
    angles = re.findall(r"\\sin\{\\left\(([^ ]+) \\right\)\}", v_line)
    assert angles == ["q_1", "q_2", "q_3"], v_line
    assert not re.search(r"q_\{", rl5_report[1])


def test_report_and_workspace_command_print_the_same_workspace(rl5_report, tmp_path):
    """Same grid, same numbers (the report sampled 31 heights, the command 41)."""
    res = subprocess.run([sys.executable, "-m", "deltagen", "workspace", "--out", str(tmp_path)],
                         capture_output=True, text=True, check=True)
    rows = [line.split() for line in res.stdout.splitlines()]
    printed = {row[0]: row[1] for row in rows if len(row) == 2}
    text = rl5_report[1]
    volume, z_min, z_max = re.search(r"Reachable volume ([0-9.]+) m³, z from ([-0-9.]+) to "
                                     r"([-0-9.]+) m", text).groups()
    assert (printed["volume_m3"], printed["z_min_m"], printed["z_max_m"]) == (volume, z_min, z_max)
    assert "41 × 41 × 41 grid (steps 84 mm in x and y, 74 mm in z" in text


@pytest.mark.parametrize("args", [["workspace", "--grid", "9"], ["report"], ["presets"]])
def test_cli_commands_run(args, tmp_path):
    out = [] if args == ["presets"] else ["--out", str(tmp_path)]
    res = subprocess.run([sys.executable, "-m", "deltagen", *args, *out],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip()


def test_cli_help_for_every_command():
    res = subprocess.run([sys.executable, "-m", "deltagen", "--help"], capture_output=True,
                         text=True, check=True)
    commands = res.stdout.split("{")[1].split("}")[0].split(",")
    assert {"generate", "check", "workspace", "report"} <= set(commands)
    for cmd in commands:
        sub = subprocess.run([sys.executable, "-m", "deltagen", cmd, "--help"],
                             capture_output=True, text=True)
        assert sub.returncode == 0 and "usage:" in sub.stdout, cmd


@pytest.mark.parametrize("args, message", [
    (["workspace", "--z", "nan"], "--z = nan m: must be finite"),
    (["workspace", "--z", "inf"], "--z = inf m: must be finite"),
    (["workspace", "--z", "5", "--grid", "9"],
     "--z = 5.0 m: the cut holds no reachable plate position (reachable heights on the grid:"),
    (["workspace", "--grid", "100000"], "--grid = 100000: must be an integer in [3, 151]"),
    (["report", "--preset", "PRESET_AS_PATH"], "a preset is a name, not a path"),
    (["report", "--preset", "../robots/autonox_rl5"], "a preset is a name, not a path"),
    (["report", "--robot", ""], "--robot = '': empty"),
    (["report", "--out", ""], "--out = '': empty"),
])
def test_cli_bad_values_exit_2_in_one_line_and_write_nothing(args, message, tmp_path):
    from deltagen.description.params import PRESETS_DIR

    args = [str(PRESETS_DIR / "autonox_rl5") if a == "PRESET_AS_PATH" else a for a in args]
    out = [] if "--out" in args else ["--out", str(tmp_path)]
    res = subprocess.run([sys.executable, "-m", "deltagen", *args, *out],
                         capture_output=True, text=True)
    assert res.returncode == 2, res.stdout + res.stderr
    assert res.stderr.count("\n") == 1 and message in res.stderr, res.stderr
    assert not list(tmp_path.iterdir())
    assert not list(PRESETS_DIR.glob("*.md")) and not list(PRESETS_DIR.glob("*.png"))


@pytest.mark.parametrize("args, message", [
    (["simulate", "--controller", "pd", "--cycles", "1", "--omega", "1e200"],
     "--omega = 1e+200 rad/s: magnitude above the limit of 100000 rad/s"),
    (["simulate", "--controller", "p-cart", "--duration", "0.2", "--kp", "1e308"],
     "--kp = 1e+308 1/s: magnitude above the limit"),
    (["simulate", "--controller", "p-cart", "--duration", "0.2", "--dc", "1e308,1,1"],
     "--dc = '1e308,1,1': entry 1e308 above the limit of 1000 in magnitude"),
    (["simulate", "--controller", "pd", "--cycles", "1", "--noise", "1e308"],
     "--noise = 1e+308 rad: magnitude above the limit of 1 rad"),
    (["export-casadi", "--models", ",", "--out", "OUT"],
     "--models = ',': no model; known models: lumped, rod"),
    (["bench", "--quick", "--c-only", "--out", "OUT/missing/results.md"],
     "/missing' does not exist (deltagen creates none: make it first)"),
    (["lumping", "--figure", ""], "--figure = '': empty"),
])
def test_cli_out_of_range_values_exit_2_before_running(args, message, tmp_path):
    """Values far outside any useful setting are refused by name before the run
    (they used to end in an OverflowError traceback or in NumPy's messages)."""
    args = [a.replace("OUT", str(tmp_path)) for a in args]
    res = subprocess.run([sys.executable, "-m", "deltagen", *args], capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 2, res.stdout + res.stderr
    assert res.stderr.count("\n") == 1 and message in res.stderr, res.stderr
    assert not list(tmp_path.iterdir())


def test_lumping_figure_into_a_directory(tmp_path):
    """--figure DIR writes DIR/lumping_error.png and says so (as figure --out DIR)."""
    res = subprocess.run([sys.executable, "-m", "deltagen", "lumping", "--figure", str(tmp_path)],
                         capture_output=True, text=True, check=True, timeout=300)
    png = tmp_path / "lumping_error.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"wrote {png}" in res.stdout
