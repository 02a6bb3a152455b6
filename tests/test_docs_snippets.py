"""The Python examples of docs/identification.md and docs/casadi.md run and print
exactly the output blocks below them; the CasADi page's table is the exported
Functions' layout."""

from __future__ import annotations

import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from deltagen.cli.app import main

DOCS = Path(__file__).resolve().parents[1] / "docs"


def doc_block(page: str, tag: str, lang: str) -> str:
    """The ``lang`` code block under ``<!-- snippet: tag -->`` in docs/``page``."""
    text = (DOCS / page).read_text(encoding="utf-8")
    match = re.search(rf"<!-- snippet: {tag}(?![\w-])[^>]*-->\n```{lang}\n(.*?)```", text,
                      re.DOTALL)
    assert match, f"docs/{page} has no {lang} block tagged {tag!r}"
    return match.group(1)


def run_snippet(page: str, tag: str, code: str, capsys) -> None:
    """Run ``code`` and compare what it prints with the page's output block."""
    exec(compile(code, f"docs/{page}", "exec"), {})
    assert capsys.readouterr().out == doc_block(page, f"{tag}-output", "text")


def test_identification_example_prints_its_output_block(capsys):
    run_snippet("identification.md", "identify-noisy",
                doc_block("identification.md", "identify-noisy", "python"), capsys)


@pytest.fixture(scope="module")
def casadi_folder(tmp_path_factory):
    """The lumped model's Functions written by the command the page shows."""
    out = tmp_path_factory.mktemp("casadi_functions")
    assert main(["export-casadi", "--models", "lumped", "--out", str(out)]) == 0
    return out


def test_casadi_example_prints_its_output_block(casadi_folder, capsys):
    code = doc_block("casadi.md", "casadi-load", "python")
    assert 'folder = Path("deltagen-out")' in code
    code = code.replace('Path("deltagen-out")', f"Path({str(casadi_folder)!r})")
    capsys.readouterr()
    run_snippet("casadi.md", "casadi-load", code, capsys)


def test_casadi_table_is_the_layout_of_the_exported_functions(casadi_folder):
    """Inputs, result size and number of check entries of every row, read from the
    saved Functions; and every saved Function has a row."""
    text = (DOCS / "casadi.md").read_text(encoding="utf-8")
    rows = re.findall(r"^\| `(\w+)` \| (p\[12\][^|]*) \| (\w+\[\d+\][^|]*) \| ([^|]+) \|$",
                      text, re.MULTILINE)
    saved = sorted(p.stem.removeprefix("delta_") for p in casadi_folder.glob("*.casadi"))
    assert sorted(r[0] for r in rows) == saved and len(saved) == 17
    for name, inputs, results, checks in rows:
        fun = ca.Function.load(str(casadi_folder / f"delta_{name}.casadi"))
        ins = [f"{fun.name_in(i)}[{fun.size1_in(i)}]" for i in range(fun.n_in())]
        assert ", ".join(ins) == inputs.strip(), name
        # one result (control_terms: five), the rod model's other size after a comma
        named = re.findall(r"(\w+)\[(\d+)\]", results.split(", rod model")[0])
        outs = [(fun.name_out(i), fun.size1_out(i)) for i in range(fun.n_out() - 1)]
        assert outs == [(n, int(k)) for n, k in named], name
        entries = sum(int(n) for n in re.findall(r"\((\d+)\)", checks))
        last = fun.n_out() - 1
        assert fun.name_out(last) == "checks" and fun.size1_out(last) == entries, name


def test_casadi_checks_are_nonnegative_exactly_where_the_kernel_is_valid(casadi_folder, model):
    """The page's rule (valid iff every check entry >= 0) against the NumPy status,
    on valid states and on invalid ones (no assembly, and a q far outside)."""
    fun = ca.Function.load(str(casadi_folder / "delta_inverse_dynamics.casadi"))
    p = (0.330, 0.125, 0.420, 1.055, 3.594, 0.0, 1.05, 3.696, 0.226, 0.626175, 2 / 3, 9.81)
    rng = np.random.default_rng(11)
    q = np.vstack([rng.uniform(-0.7, 1.4, size=(40, 3)), [[0.0, np.pi, 0.0]],
                   rng.uniform(-np.pi, np.pi, size=(40, 3))])
    zeros = np.zeros(3)
    _, status = model.inverse_dynamics_with_status(p, q, zeros, zeros)
    valid = [bool(np.all(fun(p, qi, zeros, zeros)[1].full() >= 0)) for qi in q]
    assert valid == list(status == 0)
    assert 0 < sum(valid) < len(valid)
