"""The documentation's claims that code can check.

* The README's C embedding snippet builds strictly and prints the kernels' values.
* Every snippet marked ``<!-- snippet: NAME ... -->`` in README.md or docs/*.md
  runs: C is compiled with the suite's strict flags against generated/c and
  run, Python is executed; where a ``NAME-output`` block follows, the program
  prints exactly that.  A snippet that another test file names (in quotes) is
  left to that test, which may need to prepare files for it.
* Every relative link and image of README.md, CHANGELOG.md and docs/**/*.md
  points at an existing file (and, for ``page.md#anchor``, at a heading).
* No product file, help text included, points outside the repository: not to
  the team's shared folder, not to a spec file of it, not to issue numbers.
"""

from __future__ import annotations

import contextlib
import io
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from conftest import C_DIR, C_FLAGS, ROOT, c_compiler, compile_c

README = ROOT / "README.md"
DOC_PAGES = sorted((ROOT / "docs").rglob("*.md"))
SNIPPET_PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]
LINKED_PAGES = [README, ROOT / "CHANGELOG.md", *DOC_PAGES]

SNIPPET = re.compile(r"<!-- snippet: ([\w-]+)[^>]*-->\n```(\w+)\n(.*?)```", re.DOTALL)
STRICT = [f for f in C_FLAGS if f != "-fPIC"]
THIS = Path(__file__).resolve()


def _snippets(page: Path) -> dict[str, tuple[str, str]]:
    """name -> (language, code) of every marked block of ``page``."""
    found: dict[str, tuple[str, str]] = {}
    for name, lang, code in SNIPPET.findall(page.read_text(encoding="utf-8")):
        assert name not in found, f"{page.name}: snippet {name!r} marked twice"
        found[name] = (lang, code)
    return found


def _snippet(tag: str) -> str:
    lang, code = _snippets(README).get(tag, ("", ""))
    assert lang == "c", f"README has no C snippet tagged {tag!r}"
    return code


def _run_elsewhere(name: str) -> bool:
    """True if another test file names snippet ``name`` in quotes (and so runs it:
    the README's Python session is run by tests/test_api.py, for instance)."""
    others = [p for p in sorted(ROOT.glob("tests/test_*.py")) if p.resolve() != THIS]
    quoted = re.compile(rf"[\"']{re.escape(name)}[\"']")
    return any(quoted.search(p.read_text(encoding="utf-8")) for p in others)


def _programs() -> list[tuple[str, str, str, str | None]]:
    """(page:name, language, code, expected output or None) of every snippet that
    no other test runs."""
    runnable = []
    for page in SNIPPET_PAGES:
        blocks = _snippets(page)
        for name, (lang, code) in blocks.items():
            if name.endswith("-output"):
                assert name.removesuffix("-output") in blocks, (
                    f"{page.name}: output block {name!r} follows no snippet")
                assert lang == "text", f"{page.name}: {name!r} must be a text block"
                continue
            assert lang in ("c", "python"), (
                f"{page.name}: snippet {name!r} is {lang!r}; only c and python are run")
            if _run_elsewhere(name):
                continue
            expected = blocks.get(f"{name}-output", (None, None))[1]
            runnable.append((f"{page.relative_to(ROOT)}:{name}", lang, code, expected))
    return runnable


PROGRAMS = _programs()


@pytest.fixture(scope="module")
def kernel_objects(tmp_path_factory):
    """generated/c/*.c compiled once with the strict flags, for every C snippet; without
    -O2 (the snippets test what the pages print, not the optimiser; test_c_vs_numpy
    tests the kernels at -O2), which compiles them several times faster."""
    out = tmp_path_factory.mktemp("kernels")
    objects = []
    flags = [f for f in STRICT if not f.startswith("-O")]
    for src in sorted(C_DIR.glob("*.c")):
        obj = out / f"{src.stem}.o"
        compile_c([c_compiler(), *flags, f"-I{C_DIR}", "-c", str(src), "-o", str(obj)],
                  src.name)
        objects.append(str(obj))
    return objects


def _run_c(code: str, where: Path, objects: list[str], what: str) -> str:
    src = where / "snippet.c"
    src.write_text(code, encoding="utf-8")
    exe = where / "snippet"
    compile_c([c_compiler(), *STRICT, f"-I{C_DIR}", str(src), *objects, "-lm", "-o", str(exe)],
              what)
    done = subprocess.run([str(exe)], capture_output=True, text=True)
    assert done.returncode == 0, f"{what} exited {done.returncode}:\n{done.stdout}{done.stderr}"
    return done.stdout


def _run_python(code: str, what: str) -> str:
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(code, what, "exec"), {"__name__": "__snippet__"})
    return printed.getvalue()


def test_embedding_snippet_compiles_strictly_and_prints_the_kernels_values(tmp_path, model,
                                                                           kernel_objects):
    out = _run_c(_snippet("embed"), tmp_path, kernel_objects, "README snippet")
    values = {k: np.array(v.split(), dtype=float)
              for k, v in re.findall(r"^(\w+) = (.*)$", out, re.MULTILINE)}
    p = (0.330, 0.125, 0.420, 1.055, 3.594, 0.0, 1.05, 3.696, 0.226, 0.626175, 2.0 / 3.0, 9.81)
    q, qd, qdd = np.array([0.3, 0.2, 0.4]), np.array([1.0, -0.5, 0.2]), np.array([10.0, 0, -5.0])
    x = model.fk(p, q)
    np.testing.assert_allclose(values["x"], x, atol=1e-9)
    np.testing.assert_allclose(values["M00"], model.mass_matrix(p, q, x)[0, 0], atol=1e-9)
    np.testing.assert_allclose(values["tau"], model.inverse_dynamics(p, q, qd, qdd), atol=1e-9)


def test_the_pages_carry_runnable_snippets():
    """The C API and Python pages show programs that the next test runs."""
    names = {what for what, *_ in PROGRAMS}
    for page, lang in (("docs/c-api.md", "c"), ("docs/python.md", "python")):
        assert any(w.startswith(page + ":") and l == lang for w, l, *_ in PROGRAMS), (
            f"{page} has no marked {lang} snippet")
    assert "README.md:embed" in names
    assert _run_elsewhere("python-session") and not _run_elsewhere("tick")


@pytest.mark.parametrize("what, lang, code, expected", PROGRAMS, ids=[p[0] for p in PROGRAMS])
def test_snippet_runs_and_prints_what_the_page_shows(what, lang, code, expected, tmp_path,
                                                    kernel_objects):
    if lang == "c":
        printed = _run_c(code, tmp_path, kernel_objects, what)
    else:
        printed = _run_python(code, what)
    if expected is not None:
        assert printed == expected, f"{what} printed\n{printed}\nthe page shows\n{expected}"


# ------------------------------------------------------------------ links
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
EXTERNAL = ("http://", "https://", "mailto:")


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[`*]", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    text = re.sub(r"```.*?```", "", page.read_text(encoding="utf-8"), flags=re.DOTALL)
    return {_slug(h) for h in re.findall(r"^#+ (.*)$", text, re.MULTILINE)}


def _links(page: Path) -> list[str]:
    text = re.sub(r"```.*?```", "", page.read_text(encoding="utf-8"), flags=re.DOTALL)
    return [t for t in LINK.findall(text) if not t.startswith(EXTERNAL)]


def test_slug_follows_github():
    assert _slug("The thesis's conventions") == "the-thesiss-conventions"
    assert _slug("Parameters, in this order everywhere") == "parameters-in-this-order-everywhere"
    assert _slug("Embedding the C in a controller") == "embedding-the-c-in-a-controller"


def _broken_links(page: Path) -> list[str]:
    """Each relative link of ``page`` whose file, or heading, does not exist."""
    broken = []
    for target in _links(page):
        path, _, anchor = target.partition("#")
        dest = (page.parent / path).resolve() if path else page
        if not dest.exists():
            broken.append(f"{target}: no file {dest.name}")
        elif anchor and dest.suffix == ".md" and anchor not in _anchors(dest):
            broken.append(f"{target}: no heading #{anchor} in {dest.name}")
    return broken


@pytest.mark.parametrize("page", LINKED_PAGES, ids=[str(p.relative_to(ROOT)) for p in LINKED_PAGES])
def test_every_relative_link_resolves(page):
    assert page.exists(), f"{page.relative_to(ROOT)} is missing"
    broken = _broken_links(page)
    assert not broken, f"{page.relative_to(ROOT)}:\n" + "\n".join(broken)


def test_link_check_finds_a_missing_file_and_a_missing_heading(tmp_path):
    page = tmp_path / "page.md"
    (tmp_path / "other.md").write_text("## A heading\n", encoding="utf-8")
    page.write_text("# Title\n\n[a](missing.md) [b](page.md#nowhere) [c](#title) "
                    "[d](https://example.org/x.md) [e](other.md#a-heading) ![f](other.md)\n"
                    "```\n[g](inside-code.md)\n```\n", encoding="utf-8")
    assert _broken_links(page) == ["missing.md: no file missing.md",
                                   "page.md#nowhere: no heading #nowhere in page.md"]


def test_every_page_is_in_the_index_and_the_readme_stays_a_front_door():
    """docs/README.md links every page of docs/ (the pending ones of other
    branches included), and the README stays short enough to read through."""
    index = {t.partition("#")[0] for t in _links(ROOT / "docs" / "README.md")}
    pages = {p.name for p in (ROOT / "docs").glob("*.md")} - {"README.md"}
    assert pages <= index, f"not in docs/README.md: {sorted(pages - index)}"
    assert README.stat().st_size <= 12_000, f"README.md is {README.stat().st_size} bytes"


# ------------------------------------------------------------------ nothing points outside
OUTSIDE = re.compile(r"shared/|conventions\.md|conventions file|\bissues? #?\d+", re.IGNORECASE)
PRODUCT_GLOBS = ("README.md", "CHANGELOG.md", "LICENSE", "Makefile", "pyproject.toml",
                 "docs/**/*.md", "generator/deltagen/**/*.py", "templates/*", "bench/**/*.py",
                 "bench/csrc/*", "generated/**/*", "examples/**/*", "robots/*.toml",
                 "tests/*.py")


def _product_files() -> list[Path]:
    files = {p for g in PRODUCT_GLOBS for p in ROOT.glob(g) if p.is_file()}
    files.discard(THIS)
    return sorted(f for f in files if f.suffix not in (".png", ".o", ".so", ".pyc"))


def test_no_product_file_points_outside_the_repository():
    files = _product_files()
    assert ROOT / "README.md" in files and ROOT / "bench" / "report.py" in files
    hits = [f"{f.relative_to(ROOT)}:{n}: {line.strip()}"
            for f in files
            for n, line in enumerate(f.read_text(encoding="utf-8", errors="replace")
                                     .splitlines(), 1)
            if OUTSIDE.search(line)]
    assert not hits, "points outside the repository:\n" + "\n".join(hits)


def test_no_help_text_points_outside_the_repository():
    from deltagen.cli import app as cli

    ap = cli.parser()
    sub = next(a for a in ap._actions if a.choices and "generate" in a.choices)
    texts = {"deltagen": ap.format_help(),
             **{name: p.format_help() for name, p in sub.choices.items()}}
    assert len(texts) > 10
    hits = [f"deltagen {name} --help: {line.strip()}"
            for name, text in texts.items() for line in text.splitlines() if OUTSIDE.search(line)]
    assert not hits, "\n".join(hits)


@pytest.mark.parametrize("line", ["see ../shared/spec/x", "Targets of issue 7",
                                  "(conventions file)", "per Issue #12",
                                  "the conventions.md table"])
def test_outside_pattern_catches_what_it_must(line):
    assert OUTSIDE.search(line)


@pytest.mark.parametrize("line", ["docs/model.md", "an issue with the compiler",
                                  "shared by every model"])
def test_outside_pattern_lets_ordinary_words_pass(line):
    assert not OUTSIDE.search(line)
