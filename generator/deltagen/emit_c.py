"""C emission: CasADi's code generator for the kernel bodies, Jinja templates for the API.

CasADi writes the bodies of all kernels of a model in one batch; this module
takes each body out of CasADi's file (its boilerplate carries a tool version
and unused-parameter warnings) and places it in the project's templates, which
add the public API of the conventions file, the input and status checks and
the NaN outputs on failure.
"""

from __future__ import annotations

import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from .kernels import KernelSpec, ModelSpec
from .lowering import LoweredKernel
from .params import CLOSING_RULE, PARAM_NAMES, PARAM_RULES
from .program import STATUS_NAMES
from .templating import render

_BODY = re.compile(
    r"/\* (?P<name>\w+):\(.*?\*/\n"
    r"static int casadi_f\d+\(const casadi_real\*\* arg, casadi_real\*\* res, "
    r"casadi_int\* iw, casadi_real\* w, int mem\) \{\n(?P<body>.*?)\n\}\n",
    re.DOTALL)
_HELPERS = {"casadi_sq", "casadi_sign", "casadi_fabs", "casadi_fmin", "casadi_fmax"}


@dataclass(frozen=True)
class CheckLayout:
    """Where a check's values sit in the core's ``checks`` output."""

    offset: int
    count: int
    threshold: str
    status: str
    doc: str


@dataclass(frozen=True)
class CKernel:
    """Everything the C templates need about one kernel."""

    spec: KernelSpec
    c_name: str
    body: str
    n_checks: int
    checks: tuple[CheckLayout, ...]


def casadi_bodies(lowered: tuple[LoweredKernel, ...]) -> dict[str, str]:
    """Generate all core functions with CasADi in one batch; return name -> body text."""
    cg = ca.CodeGenerator("cores.c", {"casadi_real": "double", "casadi_int": "int",
                                      "with_header": False, "verbose": False})
    for lk in lowered:
        cg.add(lk.function)
    with tempfile.TemporaryDirectory() as tmp:
        cg.generate(tmp + "/")
        text = Path(tmp, "cores.c").read_text(encoding="utf-8")
    bodies = {m["name"]: m["body"] for m in _BODY.finditer(text)}
    missing = [lk.function.name() for lk in lowered if lk.function.name() not in bodies]
    if missing:
        raise RuntimeError(f"CasADi output has no body for {missing}: its format changed")
    return {name: _clean_body(name, body) for name, body in bodies.items()}


def _clean_body(name: str, body: str) -> str:
    """Plain C99 of a body: only arg/res and the two helpers may appear."""
    body = body.replace("casadi_real", "double")
    used = set(re.findall(r"\bcasadi_\w+", body))
    if used - _HELPERS or re.search(r"\b(iw|w)\[", body):
        raise RuntimeError(f"{name}: CasADi body uses {sorted(used - _HELPERS)} or work arrays")
    return body


def _float_literal(x: float) -> str:
    return repr(float(x)).replace("inf", "HUGE_VAL")


def c_kernels(model: ModelSpec, lowered: tuple[LoweredKernel, ...]) -> tuple[CKernel, ...]:
    """Pair each kernel spec with its CasADi body and check layout."""
    bodies = casadi_bodies(lowered)
    out = []
    for lk in lowered:
        offset, layout = 0, []
        for chk in lk.spec.checks:
            layout.append(CheckLayout(offset, len(chk.values), _float_literal(chk.threshold),
                                      STATUS_NAMES[chk.status], chk.doc))
            offset += len(chk.values)
        name = lk.function.name()
        out.append(CKernel(lk.spec, name, bodies[name], offset, tuple(layout)))
    return tuple(out)


def emit_c(model: ModelSpec, lowered: tuple[LoweredKernel, ...], out_dir: Path) -> list[Path]:
    """Write ``{module}.h`` and ``{module}.c`` (and the shared ``delta_common.h``)."""
    kernels = c_kernels(model, lowered)
    helpers = sorted({h for k in kernels for h in _HELPERS if h + "(" in k.body})
    ctx = dict(model=model, kernels=kernels, helpers=helpers, param_names=PARAM_NAMES,
               param_rules=PARAM_RULES, closing_rule=CLOSING_RULE)
    files = {
        "delta_common.h": render("c_common.h.j2", ctx),
        f"{model.module}.h": render("c_header.h.j2", ctx),
        f"{model.module}.c": render("c_source.c.j2", ctx),
    }
    written = []
    for fname, text in files.items():
        path = out_dir / fname
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return written
