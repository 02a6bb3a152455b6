"""``deltagen report`` for the linear and four-axis Deltas (analysis/family_report.py).

The page of each family's preset is written once; asserted are its sections, equations
printed from the family's own derivation, an operation count row per kernel of the
family's model, a verification table whose numbers are within the limits of
``deltagen check``, and the workspace with its figures (a linear Delta's only with
--rails; without it the page says why they are missing).
"""

from __future__ import annotations

import dataclasses
import re

import pytest

from deltagen.analysis import family_report
from deltagen.cli.app import main
from deltagen.description import four_axis_params, linear_params, params

PRESETS = {"linear": "seemecnc_rostock_max_v2", "four_axis": "irb360_like_4axis"}
RAILS = "0,0.612437"  # the Rostock's carriage travel (docs/cli.md's workspace example)


@pytest.fixture(scope="module", params=sorted(PRESETS))
def page(request, tmp_path_factory):
    """(family, text) of the page of the family's preset, written by `deltagen report`."""
    family = request.param
    out = tmp_path_factory.mktemp(f"report-{family}") / "page.md"
    rails = ["--rails", RAILS] if family == "linear" else []
    assert main(["report", "--preset", PRESETS[family], *rails, "--out", str(out)]) == 0
    return family, out.read_text(encoding="utf-8"), out.parent


def _table(text: str, heading: str) -> list[list[str]]:
    block = text.split(f"## {heading}\n", 1)[1].split("\n## ", 1)[0]
    return [[c.strip() for c in ln.strip("|").split("|")] for ln in block.splitlines()
            if ln.startswith("| ") and not ln.startswith("|---")][1:]


def test_page_has_the_family_sections(page):
    family, text, _ = page
    for heading in ("Parameters", "Derivation", "Operation counts of the emitted C",
                    "Verification on this robot", "Workspace"):
        assert f"## {heading}\n" in text, heading


def test_workspace_figures_and_the_numbers_of_the_workspace_command(page, capsys):
    """The page's volume is the one `deltagen workspace` prints for the same robot."""
    family, text, folder = page
    for png in ("page_workspace_slice.png", "page_workspace_3d.png"):
        assert f"]({png})" in text and (folder / png).stat().st_size > 1000
    rails = ["--rails", RAILS] if family == "linear" else []
    capsys.readouterr()
    assert main(["workspace", "--preset", PRESETS[family], *rails, "--out",
                 str(folder)]) == 0
    printed = dict(line.split() for line in capsys.readouterr().out.splitlines()
                   if re.match(r"^volume_m3 ", line))
    assert f"Reachable volume {float(printed['volume_m3']):.4g} m³" in text
    if family == "linear":
        assert "[0, 0.612437] m" in text


def test_a_linear_page_without_rails_says_why_it_has_no_figures(tmp_path):
    out = tmp_path / "r.md"
    assert main(["report", "--preset", PRESETS["linear"], "--out", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert family_report.RAILS_NOTE in text and "![" not in text
    assert not list(tmp_path.glob("*.png"))


@pytest.mark.parametrize("preset", ["irb360_like_4axis", "autonox_rl5"])
def test_rails_are_refused_for_other_families(preset, tmp_path, capsys):
    assert main(["report", "--preset", preset, "--rails", RAILS,
                 "--out", str(tmp_path / "r.md")]) == 2
    assert "linear Deltas only" in capsys.readouterr().err
    assert not (tmp_path / "r.md").exists()


def test_parameters_are_the_presets_values(page):
    family, text, _ = page
    path = params.preset_path(PRESETS[family], family)
    p = (linear_params.load_linear_robot(path) if family == "linear"
         else four_axis_params.load_four_axis_robot(path)).as_tuple()
    rows = _table(text, "Parameters")
    names = family_report.model_spec(family).parameters.names
    assert [r[0].strip("`") for r in rows] == list(names)
    assert [float(r[1]) for r in rows] == pytest.approx(p, rel=1e-5)


def test_equations_are_the_familys(page):
    family, text, _ = page
    if family == "linear":
        assert r"s_{1} = " not in text and "$$ s_1 = " in text
        assert r"- q_1 + z" in text           # the carriage height enters s_1 linearly
        assert r"m_c = m_{carriage} + m_{forearm} r_{forearm}" in text
    else:
        assert r"J = -S^{-1} D" in text      # the arms' derivation of the rotary Delta
        assert r"i_4 = i_{motor4} + i_{tool}" in text and "h_{shaft}" in text


def test_an_operation_count_row_per_kernel(page):
    family, text, _ = page
    model = family_report.model_spec(family)
    rows = _table(text, "Operation counts of the emitted C")
    assert [r[0].strip("`") for r in rows] == [f"{model.prefix}_{k.name}" for k in model.kernels]
    for r in rows:
        total, parts = int(r[1]), [int(v) for v in r[2:]]
        assert total >= sum(parts) - parts[-1] and total > 0, r


def test_verification_numbers_are_within_the_check_limits(page):
    _, text, _ = page
    rows = {r[0]: r[1] for r in _table(text, "Verification on this robot")}
    c_row = next(k for k in rows if k.startswith("C against NumPy"))
    assert float(rows[c_row]) <= 1e-12
    assert float(next(v for k, v in rows.items() if k.startswith("J vs FD"))) < 1e-6
    assert float(next(v for k, v in rows.items() if k.startswith("J^-1 J"))) < 1e-12
    assert float(next(v for k, v in rows.items() if "smallest eigenvalue" in k)) > 0


def test_a_broken_robot_is_refused_naming_the_field(tmp_path):
    robot = linear_params.load_linear_preset(PRESETS["linear"])
    with pytest.raises(ValueError, match="l_b"):
        family_report.write_family_report(dataclasses.replace(robot, l_b=-0.3), "bad", tmp_path)
    assert not (tmp_path / "bad.md").exists()


def test_report_of_a_linear_robot_file(tmp_path, capsys):
    src = params.preset_path(PRESETS["linear"], "linear")
    robot = tmp_path / "my_rostock.toml"
    robot.write_text(src.read_text(encoding="utf-8"), encoding="utf-8")
    assert main(["report", "--robot", str(robot), "--out", str(tmp_path)]) == 0
    text = (tmp_path / "my_rostock.md").read_text(encoding="utf-8")
    assert text.startswith("# Model report: my_rostock") and "delta_linear_" in text
    assert re.search(r"my_rostock\.md$", capsys.readouterr().out.strip())
