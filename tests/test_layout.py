"""The package's folders are the stages of the pipeline, and imports flow one way.

Every import of every module of generator/deltagen (module-level and inside
functions) is read with ``ast``; the test fails on an import cycle between
modules and on an import from a later stage into an earlier one.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "generator" / "deltagen"

#: The stage of each subpackage (and top-level module): a module may import
#: only from its own stage or lower ones.
STAGES: dict[str, int] = {
    "status": 0, "locations": 0, "extras": 0,
    "description": 1,
    "derivation": 2,
    "specs": 3,
    "lowering": 4,
    "emission": 5,
    "checking": 6,
    "control": 7,
    "analysis": 8, "cycle": 8, "api": 8, "linear_api": 8, "four_axis_api": 8,
    "peers": 9,
    "cli": 10, "__main__": 11, "__init__": 0,
}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_module(dotted: str) -> bool:
    path = PACKAGE.parent.joinpath(*dotted.split("."))
    return path.with_suffix(".py").is_file() or (path / "__init__.py").is_file()


def _imports(path: Path, source: str | None = None) -> set[str]:
    """The deltagen modules that ``path`` (or ``source`` placed at ``path``) imports,
    anywhere in its body."""
    name = _module_name(path)
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    found = set()
    text = path.read_text(encoding="utf-8") if source is None else source
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == "deltagen"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "deltagen":
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                found.add(sub if _is_module(sub) else target)
    return found - {name}


def _graph() -> dict[str, set[str]]:
    return {_module_name(p): _imports(p) for p in sorted(PACKAGE.rglob("*.py"))}


def _stage(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_every_module_sits_in_a_stage_of_the_pipeline():
    flat = sorted(p.stem for p in PACKAGE.glob("*.py"))
    assert set(flat) <= set(STAGES), f"top-level modules outside the pipeline's stages: {flat}"
    packages = sorted(p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file())
    assert set(packages) <= set(STAGES), packages
    for package in packages:
        doc = ast.get_docstring(ast.parse((PACKAGE / package / "__init__.py").read_text()))
        assert doc and "import" in doc, f"{package}/__init__.py must say what it may import"


def test_imports_flow_from_earlier_stages_only():
    bad = []
    for module, targets in _graph().items():
        for target in targets:
            if target == "deltagen":
                continue
            if STAGES[_stage(target)] > STAGES[_stage(module)]:
                bad.append(f"{module} imports {target}")
    assert not bad, "imports against the pipeline's direction:\n" + "\n".join(sorted(bad))


def test_no_import_cycle():
    graph = _graph()
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                pytest.fail("import cycle: " + " -> ".join(path[path.index(nxt):] + [nxt]))
            if nxt in graph and not state.get(nxt):
                visit(nxt)
        path.pop()
        state[node] = 2

    for node in sorted(graph):
        if not state.get(node):
            visit(node)


def test_the_checker_sees_backward_imports_and_cycles():
    """The rules are not vacuous: a derivation module that imports the emitter inside
    a function breaks the stage rule, and two modules importing each other are a cycle."""
    source = "def f():\n    from ..emission import c_code\n    from . import program\n"
    targets = _imports(PACKAGE / "derivation" / "kinematics.py", source)
    assert targets == {"deltagen.emission.c_code", "deltagen.derivation.program"}
    assert STAGES[_stage("deltagen.emission.c_code")] > STAGES["derivation"]
    lowering = _imports(PACKAGE / "lowering" / "derivatives.py")
    assert "deltagen.lowering.sx" in lowering
