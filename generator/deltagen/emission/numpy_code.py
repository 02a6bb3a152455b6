"""NumPy emission: the same kernel programs printed as vectorised NumPy with CSE.

Per kernel, the program's assignments, outputs and check values go through
SymPy's common-subexpression elimination together; the result is ordered by
dependency, pruned to what the outputs and checks use, and printed with
SymPy's NumPy printer.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from ..specs.kernels import KernelSpec, ModelSpec
from ..derivation.program import STATUS_NAMES, Tolerances, active_checks
from .templating import render


class _Printer(NumPyPrinter):
    """NumPy printer: 1/x rather than x**(-1.0); Min/Max as nested numpy.minimum/maximum."""

    def _print_Pow(self, expr, rational=False):
        if expr.exp.is_Integer and expr.exp < 0:
            base = self.parenthesize(expr.base ** -expr.exp, 0)
            return f"1/({base})" if expr.exp != -1 else f"1/{self.parenthesize(expr.base, 100)}"
        return super()._print_Pow(expr, rational=rational)


    def _nested(self, fn: str, args) -> str:
        text = self._print(args[0])
        for a in args[1:]:
            text = f"numpy.{fn}({text}, {self._print(a)})"
        return text

    def _print_Min(self, expr):
        return self._nested("minimum", expr.args)

    def _print_Max(self, expr):
        return self._nested("maximum", expr.args)


_PRINTER = _Printer({"fully_qualified_modules": True})


def _numeric_constants(expr: sp.Expr) -> sp.Expr:
    """Irrational constants such as sqrt(3) as 17-digit floats (computed once, not per call)."""
    repl = {a: sp.Float(a.evalf(25), 17) for a in expr.atoms(sp.Pow)
            if a.is_number and not a.is_Rational}
    return expr.xreplace(repl) if repl else expr


@dataclass(frozen=True)
class PyCheck:
    """A check as the NumPy template prints it."""

    values: tuple[str, ...]
    threshold: str
    status: str
    doc: str


@dataclass(frozen=True)
class PyKernel:
    """Everything the NumPy template needs about one kernel."""

    spec: KernelSpec
    unpack: tuple[tuple[str, str], ...]
    lines: tuple[tuple[str, str], ...]
    outputs: tuple[str, ...]
    checks: tuple[PyCheck, ...]


def _ordered(assignments: list[tuple[sp.Symbol, sp.Expr]]) -> list[tuple[sp.Symbol, sp.Expr]]:
    """Stable topological order: every assignment after the ones it reads."""
    defined = {s for s, _ in assignments}
    done: set[sp.Symbol] = set()
    pending = list(assignments)
    ordered = []
    while pending:
        rest = []
        for sym, expr in pending:
            if (expr.free_symbols & defined) <= done:
                ordered.append((sym, expr))
                done.add(sym)
            else:
                rest.append((sym, expr))
        if len(rest) == len(pending):
            raise RuntimeError("cyclic assignments")
        pending = rest
    return ordered


def _live(assignments: list[tuple[sp.Symbol, sp.Expr]], roots: list[sp.Expr]):
    """Drop assignments that no root depends on."""
    needed = set().union(*(r.free_symbols for r in roots)) if roots else set()
    kept = []
    for sym, expr in reversed(assignments):
        if sym in needed:
            kept.append((sym, expr))
            needed |= expr.free_symbols
    return list(reversed(kept))


def py_kernel(spec: KernelSpec, tolerances: Tolerances = Tolerances()) -> PyKernel:
    """Bind the tolerances, CSE over the whole kernel, then order, prune and print
    (checks whose tolerance is None are left out)."""
    bindings = tolerances.bindings(spec.name)
    spec = replace(spec, checks=active_checks(spec.checks, bindings))
    check_values = [v for c in spec.checks for v in c.values]
    exprs = [e for _, e in spec.steps] + list(spec.output_exprs) + check_values
    bind = {s: sp.Float(v, 17) for s, v in bindings.items() if v is not None}
    repl, reduced = sp.cse([_numeric_constants(sp.sympify(e).xreplace(bind)) for e in exprs],
                           symbols=sp.numbered_symbols("_t"), order="canonical")
    n = len(spec.steps)
    assigns = list(repl) + [(s, r) for (s, _), r in zip(spec.steps, reduced[:n])]
    roots = reduced[n:]
    assigns = _live(_ordered(assigns), roots)
    outputs = tuple(_PRINTER.doprint(e) for e in roots[:len(spec.output_exprs)])
    values = iter(roots[len(spec.output_exprs):])
    checks = tuple(PyCheck(tuple(_PRINTER.doprint(next(values)) for _ in c.values),
                           repr(float(c.threshold)), STATUS_NAMES[c.status][6:], c.doc)
                   for c in spec.checks)
    lines = tuple((str(s), _PRINTER.doprint(e)) for s, e in assigns)
    unpack = tuple((", ".join(str(s) for s in syms), port.name)
                   for port, syms in zip(spec.inputs[1:], spec.input_symbols[1:]))
    return PyKernel(spec, unpack, lines, outputs, checks)


_COUNT_WORDS = {9: "nine", 12: "twelve", 19: "nineteen"}


_PARAMS_CLASS = {"rotary": "RobotParams", "linear": "LinearRobotParams",
                 "four_axis": "FourAxisRobotParams"}


def _state_size(model: ModelSpec) -> int:
    """The length of every state argument of the model (3, or 4 for the four-axis Delta)."""
    sizes = {port.size for k in model.kernels for port in k.inputs[1:]}
    if len(sizes) != 1:
        raise ValueError(f"{model.prefix}: state arguments of sizes {sorted(sizes)}; the NumPy "
                         "module takes one size")
    return sizes.pop()


def emit_numpy(model: ModelSpec, out_dir: Path) -> list[Path]:
    """Write ``{module}.py``."""
    pset = model.parameters
    ctx = dict(model=model, kernels=tuple(py_kernel(k) for k in model.kernels),
               param_names=pset.names, param_rules=pset.rules("double"),
               relations=pset.relations, param_count=_COUNT_WORDS.get(pset.size, str(pset.size)),
               params_class=_PARAMS_CLASS[pset.family], state_size=_state_size(model))
    path = out_dir / f"{model.module}.py"
    path.write_text(render("numpy_module.py.j2", ctx), encoding="utf-8")
    return [path]
