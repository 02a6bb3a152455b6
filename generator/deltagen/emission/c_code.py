"""C emission: CasADi's code generator for the kernel bodies, Jinja templates for the API.

CasADi writes the bodies of all kernels of a model in one batch; this module
takes each body out of CasADi's file (its boilerplate carries a tool version
and unused-parameter warnings) and places it in the project's templates, which
add the public API of docs/model.md, the input and status checks and
the NaN outputs on failure.
"""

from __future__ import annotations

import re
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from ..description import paramset
from ..specs.kernels import KernelSpec, ModelSpec
from ..lowering.sx import LoweredKernel
from ..derivation.program import STATUS_NAMES, Tolerances
from .c_lanes import hoisted_trig, lane_body
from .templating import render

_BODY = re.compile(
    r"/\* (?P<name>\w+):\(.*?\*/\n"
    r"static int casadi_f\d+\(const casadi_real\*\* arg, casadi_real\*\* res, "
    r"casadi_int\* iw, casadi_real\* w, int mem\) \{\n(?P<body>.*?)\n\}\n",
    re.DOTALL)
_HELPERS = {"casadi_sq", "casadi_sign", "casadi_fabs", "casadi_fmin", "casadi_fmax"}


@dataclass(frozen=True)
class CVariant:
    """One C flavour of a model: symbol prefix, file stem, floating type, tolerances and
    the family's parameter set (its C struct)."""

    prefix: str
    module: str
    real: str = "double"
    tolerances: Tolerances = Tolerances()
    parameters: paramset.ParameterSet = paramset.ROTARY

    @property
    def params_type(self) -> str:
        return self.parameters.struct(self.real)

    @property
    def math_suffix(self) -> str:
        """Suffix of the C99 math functions for this type (sinf, sqrtf, ...)."""
        return "" if self.real == "double" else "f"

    def literal(self, x: float) -> str:
        """A C floating literal of x that reads back exactly, e.g. 1e+15 (not
        1000000000000000.0), 0.0 (never the integer 0)."""
        text, short = repr(float(x)), f"{float(x):g}"
        if float(short) == float(x) and len(short) < len(text) and ("e" in short or "." in short):
            text = short
        return text + self.math_suffix


# Single precision: every OK result within 1e-3 (normwise, relative) of the exact one.
# Measured round-off (eps = 6e-8, seeded robots bisected towards the reach and the
# assembly limits, and the fuzz target, docs/accuracy-float.md): ik <= 4 eps (C + 2
# l_b^2) / w, fk <= 11 eps / mu2, J^-1 and the measures <= 6 eps / (mu1 mu2), J and
# everything built on it, with x from deltaf_fk, <= 55 eps / (mu1 mu2^2).  Each
# threshold holds the bound at <= 5e-4 with a factor >= 1.5 to spare: tol >= K * 1.8e-4.
_FLOAT_ACCURACY = (
    ("jacobian_inverse", 1e-3), ("singularity_measures", 5e-4),
    # x = fk(q), inside the kernel or handed in from deltaf_fk: fk's own error
    # (~ eps l_b / mu2 along the plane's normal, below the consistency check's reach)
    # adds to J's, measured K <= 55 (fuzz, type-2 family): tol >= 55 * 1.8e-4 = 1e-2
    ("jacobian", 1e-2), ("jdot_qdot", 1e-2), ("mass_matrix", 1e-2), ("coriolis", 1e-2),
    ("coriolis_matrix", 1e-2), ("gravity", 1e-2), ("inverse_dynamics", 1e-2),
    ("forearm_force", 1e-2), ("regressor", 1e-2),
    ("inverse_dynamics_derivatives", 1e-2), ("forward_dynamics", 1e-2),
    ("forward_dynamics_derivatives", 1e-2), ("control_terms", 1e-2),
)
# fold and reach (ik's w / rho) must exceed sqrt(4 eps) = 4.9e-4 in float, as in double
# (program.Tolerances): a computed square-root argument >= 0 could stand for a true
# negative below that.
FLOAT_TOLERANCES = Tolerances(singular=1e-4, closure=1e-4, fold=1e-3, reach=1e-3, metric=2e-3,
                              ik_reach=1e-3, fk_parallel=2e-3, consistency=1e-4,
                              accuracy=_FLOAT_ACCURACY)
_MATH = ("sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sqrt", "fabs", "fmin", "fmax",
         "exp", "log", "pow")
_LITERAL = re.compile(r"(?<![\w.])((?:\d+\.\d*|\.\d+)(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+)")


def _retyped(body: str, ctype: str, suffix: str) -> str:
    """A double body in ``ctype``: the type, the math functions and the literals
    take ``suffix`` (sin -> sinf, 0.5 -> 0.5f for float; l and L for long double)."""
    body = body.replace("double", ctype)
    body = re.sub(r"\b(" + "|".join(_MATH) + r")\(", r"\1" + suffix.lower() + "(", body)
    return _LITERAL.sub(r"\1" + suffix, body)


def to_single_precision(body: str) -> str:
    """A double body as float: the type, the math functions (sinf, ...) and f-suffixed literals."""
    return _retyped(body, "float", "f")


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
    api_name: str
    c_name: str
    body: str
    n_checks: int
    checks: tuple[CheckLayout, ...]
    lane_body: str = ""
    core_body: str = ""                       # body with its inputs' sin and cos hoisted
    trig: tuple[tuple[int, int], ...] = ()    # (argument, element) of each hoisted input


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


def c_kernels(variant: CVariant, lowered: tuple[LoweredKernel, ...]) -> tuple[CKernel, ...]:
    """Pair each kernel spec with its CasADi body and check layout."""
    bodies = casadi_bodies(lowered)
    out = []
    for lk in lowered:
        offset, layout = 0, []
        for chk in lk.spec.checks:
            layout.append(CheckLayout(offset, len(chk.values), variant.literal(chk.threshold),
                                      STATUS_NAMES[chk.status], chk.doc))
            offset += len(chk.values)
        name = lk.function.name()
        body = bodies[name] if variant.real == "double" else to_single_precision(bodies[name])
        core, trig = hoisted_trig(body, len(lk.spec.inputs))
        out.append(CKernel(lk.spec, f"{variant.prefix}_{lk.spec.name}", name, body, offset,
                           tuple(layout), lane_body(body), core, trig))
    return tuple(out)


def _bounded_both_ways(rules: tuple[tuple[str, str, float], ...], names: tuple[str, ...]
                       ) -> bool:
    """Whether every parameter has a finite lower and a finite upper bound, so that
    the rules alone refuse NaN and Inf (no separate finiteness check needed)."""
    lower = {n for n, op, b in rules if op in (">", ">=", "0|>=") and b > float("-inf")}
    upper = {n for n, op, b in rules if op in ("<", "<=") and b < float("inf")}
    return set(names) <= (lower & upper)


def _lane_context(variant: CVariant) -> dict[str, object]:
    """What templates/c_lanes.c.j2 needs: the bytes of one value, the integer of the
    same size (for the lane masks) and the libm functions applied lane by lane
    (besides sqrt, sin and cos, which the template writes out)."""
    size = 8 if variant.real == "double" else 4
    return dict(real_bytes=size, lane_int="long long" if size == 8 else "int",
                lane_libm=[("atan2", 2), ("fmin", 2), ("fmax", 2)])


def emit_c(model: ModelSpec, lowered: tuple[LoweredKernel, ...], out_dir: Path,
           variant: CVariant) -> tuple[list[Path], tuple[CKernel, ...]]:
    """Write ``{variant.module}.h`` and ``.c`` (and the shared ``delta_common.h``);
    return the files and the kernels as emitted (for the fuzz target)."""
    kernels = c_kernels(variant, lowered)
    helpers = sorted({h for k in kernels for h in _HELPERS if h + "(" in k.body})
    pset = model.parameters
    rules = pset.rules(variant.real)
    ctx = dict(model=model, v=variant, real=variant.real, f=variant.math_suffix,
               kernels=kernels, helpers=helpers, param_names=pset.names,
               param_fields=list(zip(pset.names, pset.comments)), family=pset.family,
               param_rules=[(n, op, variant.literal(b)) for n, op, b in rules],
               params_bounded=_bounded_both_ways(rules, pset.names),
               relations=pset.relations, **_lane_context(variant))
    files = {
        "delta_common.h": render("c_common.h.j2", ctx),
        f"{variant.module}.h": render("c_header.h.j2", ctx),
        f"{variant.module}.c": render("c_source.c.j2", ctx),
    }
    written = []
    for fname, text in files.items():
        path = out_dir / fname
        path.write_text(text, encoding="utf-8")
        written.append(path)
    return written, kernels


def to_long_double(body: str) -> str:
    """A double body as long double: the type, the math functions (sinl, ...),
    L-suffixed literals and the helpers renamed ld_casadi_*."""
    return re.sub(r"\bcasadi_", "ld_casadi_", _retyped(body, "long double", "L"))


@dataclass(frozen=True)
class _TruthKernel:
    spec: KernelSpec
    api_name: str
    c_name: str
    ld_body: str
    n_checks: int


def emit_fuzz_truth(variants: list[tuple[CVariant, tuple[CKernel, ...]]], out_dir: Path
                    ) -> list[Path]:
    """Write ``delta_fuzz_truth.h``: the long-double cores of every double kernel and
    the near-singular state families of the fuzz target."""
    kernels = [_TruthKernel(k.spec, k.api_name, k.c_name, to_long_double(k.body), k.n_checks)
               for v, ks in variants if v.real == "double" for k in ks]
    helpers = sorted({h for k in kernels for h in _HELPERS if "ld_" + h + "(" in k.ld_body})
    path = out_dir / "delta_fuzz_truth.h"
    path.write_text(render("c_fuzz_truth.h.j2", dict(kernels=kernels, ld_helpers=helpers)),
                    encoding="utf-8")
    return [path]


def emit_fuzz(variants: list[tuple[CVariant, tuple[CKernel, ...]]], out_dir: Path) -> list[Path]:
    """Write ``delta_fuzz.c``: a libFuzzer target over every kernel of every C variant
    (and ``delta_fuzz_truth.h``, which it includes)."""
    ports = sorted({port.name for _, ks in variants for k in ks for port in k.spec.inputs[1:]},
                   key=lambda n: (n not in ("q", "x"), n))
    widest_in = max(port.size for _, ks in variants for k in ks for port in k.spec.inputs[1:])
    widest_out = max(k.spec.output_size for _, ks in variants for k in ks)
    ctx = dict(variants=[_FuzzVariant(v.prefix, v.module, v.real, ks) for v, ks in variants],
               ports=ports, pool=2 * widest_in, out_size=2 * widest_out)
    path = out_dir / "delta_fuzz.c"
    path.write_text(render("c_fuzz.c.j2", ctx), encoding="utf-8")
    return [path] + emit_fuzz_truth(variants, out_dir) + emit_fuzz_float(variants, out_dir)


@dataclass(frozen=True)
class _FloatPair:
    """A single-precision kernel and the double kernel of the same model whose
    long-double core is its truth."""
    api_name: str
    truth: CKernel
    takes_x: bool


def float_truth_pairs(variants: list[tuple[CVariant, tuple[CKernel, ...]]]
                      ) -> tuple[list[_FloatPair], dict[str, CKernel]]:
    """Each float kernel with the double kernel of the same name in the double flavour
    of its model, the one listed just before it (generate writes a model's double
    flavour, then its float one); and per float prefix that flavour's fk."""
    pairs, fks, same = [], {}, {}
    for v, ks in variants:
        if v.real == "double":
            same = {k.spec.name: k for k in ks}
            continue
        if sorted(same) != sorted(k.spec.name for k in ks):
            raise ValueError(f"{v.prefix}: no double flavour with the same kernels before it")
        fks[v.prefix] = same["fk"]
        pairs += [_FloatPair(k.api_name, same[k.spec.name], k.spec.name != "ik" and "x" in
                             [port.name for port in k.spec.inputs]) for k in ks]
    return pairs, fks


def emit_fuzz_float(variants: list[tuple[CVariant, tuple[CKernel, ...]]], out_dir: Path
                    ) -> list[Path]:
    """Write ``delta_fuzz_float.h``: the accuracy checks of the single-precision
    kernels against the long-double cores of ``delta_fuzz_truth.h`` and the states
    bisected towards the edges of the float kernels' OK regions."""
    pairs, fks = float_truth_pairs(variants)
    (prefix, fk), = fks.items()       # the template is written for one float flavour
    path = out_dir / "delta_fuzz_float.h"
    path.write_text(render("c_fuzz_float.h.j2", dict(pairs=pairs, fk=fk, prefix=prefix,
                                                     q_kernels=[pr for pr in pairs
                                                                if pr.truth.spec.name != "ik"])),
                    encoding="utf-8")
    return [path]


@dataclass(frozen=True)
class _FuzzVariant:
    prefix: str
    module: str
    real: str
    kernels: tuple[CKernel, ...]


def emit_build_files(variants: list[tuple[CVariant, tuple[CKernel, ...]]],
                     out_dir: Path) -> list[Path]:
    """CMakeLists.txt (static library), its pkg-config template and a Makefile fragment."""
    ctx = dict(variants=[v for v, _ in variants])
    files = {"CMakeLists.txt": "c_cmake.txt.j2", "delta_kernels.pc.in": "c_pkgconfig.pc.j2",
             "delta_kernels.mk": "c_make.mk.j2"}
    written = []
    for fname, template in files.items():
        path = out_dir / fname
        path.write_text(render(template, ctx), encoding="utf-8")
        written.append(path)
    return written
