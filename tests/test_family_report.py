"""``deltagen report`` for the linear and four-axis Deltas (analysis/family_report.py).

The page of each family's preset is written once; asserted are its sections, equations
printed from the family's own derivation, an operation count row per kernel of the
family's model, a verification table whose numbers are within the limits of
``deltagen check``, and the note that the workspace figures are left out.
"""

from __future__ import annotations

import re

import pytest

from deltagen.analysis import family_report
from deltagen.cli.app import main
from deltagen.description import four_axis_params, linear_params, params

PRESETS = {"linear": "seemecnc_rostock_max_v2", "four_axis": "irb360_like_4axis"}


@pytest.fixture(scope="module", params=sorted(PRESETS))
def page(request, tmp_path_factory):
    """(family, text) of the page of the family's preset, written by `deltagen report`."""
    family = request.param
    out = tmp_path_factory.mktemp(f"report-{family}") / "page.md"
    assert main(["report", "--preset", PRESETS[family], "--out", str(out)]) == 0
    return family, out.read_text(encoding="utf-8")


def _table(text: str, heading: str) -> list[list[str]]:
    block = text.split(f"## {heading}\n", 1)[1].split("\n## ", 1)[0]
    return [[c.strip() for c in ln.strip("|").split("|")] for ln in block.splitlines()
            if ln.startswith("| ") and not ln.startswith("|---")][1:]


def test_page_has_the_family_sections(page):
    family, text = page
    for heading in ("Parameters", "Derivation", "Operation counts of the emitted C",
                    "Verification on this robot", "Workspace"):
        assert f"## {heading}\n" in text, heading
    assert family_report.WORKSPACE_NOTE in text and "![" not in text


def test_parameters_are_the_presets_values(page):
    family, text = page
    path = params.preset_path(PRESETS[family], family)
    p = (linear_params.load_linear_robot(path) if family == "linear"
         else four_axis_params.load_four_axis_robot(path)).as_tuple()
    rows = _table(text, "Parameters")
    names = family_report.model_spec(family).parameters.names
    assert [r[0].strip("`") for r in rows] == list(names)
    assert [float(r[1]) for r in rows] == pytest.approx(p, rel=1e-5)


def test_equations_are_the_familys(page):
    family, text = page
    if family == "linear":
        assert r"s_{1} = " not in text and "$$ s_1 = " in text
        assert r"- q_1 + z" in text           # the carriage height enters s_1 linearly
        assert r"m_c = m_{carriage} + m_{forearm} r_{forearm}" in text
    else:
        assert r"J = -S^{-1} D" in text      # the arms' derivation of the rotary Delta
        assert r"i_4 = i_{motor4} + i_{tool}" in text and "h_{shaft}" in text


def test_an_operation_count_row_per_kernel(page):
    family, text = page
    model = family_report.model_spec(family)
    rows = _table(text, "Operation counts of the emitted C")
    assert [r[0].strip("`") for r in rows] == [f"{model.prefix}_{k.name}" for k in model.kernels]
    for r in rows:
        total, parts = int(r[1]), [int(v) for v in r[2:]]
        assert total >= sum(parts) - parts[-1] and total > 0, r


def test_verification_numbers_are_within_the_check_limits(page):
    _, text = page
    rows = {r[0]: r[1] for r in _table(text, "Verification on this robot")}
    c_row = next(k for k in rows if k.startswith("C against NumPy"))
    assert float(rows[c_row]) <= 1e-12
    assert float(next(v for k, v in rows.items() if k.startswith("J vs FD"))) < 1e-6
    assert float(next(v for k, v in rows.items() if k.startswith("J^-1 J"))) < 1e-12
    assert float(next(v for k, v in rows.items() if "smallest eigenvalue" in k)) > 0


def test_a_broken_robot_is_refused_naming_the_field(tmp_path):
    p = list(linear_params.load_linear_preset(PRESETS["linear"]).as_tuple())
    p[2] = -0.3  # l_b
    with pytest.raises(ValueError, match="l_b"):
        family_report.write_family_report("linear", tuple(p), "bad", tmp_path)
    assert not (tmp_path / "bad.md").exists()


def test_report_of_a_linear_robot_file(tmp_path, capsys):
    src = params.preset_path(PRESETS["linear"], "linear")
    robot = tmp_path / "my_rostock.toml"
    robot.write_text(src.read_text(encoding="utf-8"), encoding="utf-8")
    assert main(["report", "--robot", str(robot), "--out", str(tmp_path)]) == 0
    text = (tmp_path / "my_rostock.md").read_text(encoding="utf-8")
    assert text.startswith("# Model report: my_rostock") and "delta_linear_" in text
    assert re.search(r"my_rostock\.md$", capsys.readouterr().out.strip())
