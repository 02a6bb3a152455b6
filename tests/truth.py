"""High-precision truth: a kernel's own derived program evaluated at 50 digits.

Each kernel is a straight-line SymPy program (``KernelSpec.steps``, then
``output_exprs`` and the check values).  Printed once as Python source over
mpmath and evaluated with ``mp.dps = DIGITS``, it gives the exact value of the
same mathematics at the same (double) inputs up to ~1e-50: the round-off truth
for the double kernels.  The difference between a kernel's double result and
this value is its round-off error, nothing else (the formulas are the same).

    truth = KernelTruth.of("lumped")            # or "rod"
    out, status = truth.evaluate("forward_dynamics", p, q, qd, tau)
    rel = relative_error(double_out, out)       # ||a - b||_2 / ||b||_2

``status`` is the status the checks give at 50 digits (the first failing check
wins, as in the kernels).  Evaluation costs ~1e-5 s per program step per state.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, replace
from typing import Callable, Sequence

import mpmath
import numpy as np
import sympy as sp
from sympy.printing.pycode import MpmathPrinter

from deltagen.emission.pipeline import MODELS
from deltagen.derivation.program import OK, TOL, Tolerances, active_checks

DIGITS = 50


class _Printer(MpmathPrinter):
    """mpmath source; sign(0) = 0 like the kernels' sign, Min/Max as min/max."""

    def _print_sign(self, expr):
        return f"mpmath.sign({self._print(expr.args[0])})"

    def _print_Min(self, expr):
        return "min(" + ", ".join(self._print(a) for a in expr.args) + ")"

    def _print_Max(self, expr):
        return "max(" + ", ".join(self._print(a) for a in expr.args) + ")"


_PRINTER = _Printer({"fully_qualified_modules": True})


@dataclass(frozen=True)
class CompiledKernel:
    """One kernel as an mpmath function: (inputs...) -> (outputs, check values)."""

    name: str
    fn: Callable
    check_sizes: tuple[int, ...]
    check_thresholds: tuple[float, ...]
    check_statuses: tuple[int, ...]
    output_shape: tuple[int, ...]


def _name(sym: sp.Symbol) -> str:
    return "v_" + str(sym)


def compile_kernel(spec, tolerances: Tolerances = Tolerances()) -> CompiledKernel:
    """Print the program of ``spec`` as one Python function over mpmath numbers
    (the checks whose tolerance is None in ``tolerances`` left out, as the emitters do)."""
    bindings = tolerances.bindings(spec.name)
    spec = replace(spec, checks=active_checks(spec.checks, bindings))
    binds = {s: sp.Float(v, 30) for s, v in bindings.items() if v is not None}
    args = [_name(s) for group in spec.input_symbols for s in group]
    renames = {s: sp.Symbol(_name(s)) for group in spec.input_symbols for s in group}
    renames.update({s: sp.Symbol(_name(s)) for s, _ in spec.steps})
    renames.update(binds)
    lines = [f"def kernel({', '.join(args)}):"]
    for sym, expr in spec.steps:
        lines.append(f"    {_name(sym)} = {_PRINTER.doprint(expr.xreplace(renames))}")
    outs = [_PRINTER.doprint(sp.sympify(e).xreplace(renames)) for e in spec.output_exprs]
    chks = [_PRINTER.doprint(sp.sympify(v).xreplace(renames))
            for c in spec.checks for v in c.values]
    lines.append(f"    return [{', '.join(outs)}], [{', '.join(chks)}]")
    namespace = {"mpmath": mpmath}
    exec(compile("\n".join(lines), f"<truth {spec.name}>", "exec"), namespace)  # noqa: S102
    return CompiledKernel(spec.name, namespace["kernel"],
                          tuple(len(c.values) for c in spec.checks),
                          tuple(c.threshold for c in spec.checks),
                          tuple(c.status for c in spec.checks),
                          spec.output.shape if len(spec.outputs) == 1 else (spec.output_size,))


class KernelTruth:
    """The 50-digit evaluation of every kernel of one model ("lumped" or "rod")."""

    def __init__(self, model: str, tolerances: Tolerances = Tolerances()):
        self.model = MODELS[model]()
        self._specs = {k.name: k for k in self.model.kernels}
        self._tolerances = tolerances

    @classmethod
    @functools.lru_cache(maxsize=None)
    def of(cls, model: str) -> "KernelTruth":
        """One cached instance per model."""
        return cls(model)

    @functools.lru_cache(maxsize=None)
    def compiled(self, kernel: str) -> CompiledKernel:
        return compile_kernel(self._specs[kernel], self._tolerances)

    def evaluate(self, kernel: str, p: Sequence[float], *states: Sequence[float]
                 ) -> tuple[np.ndarray, int]:
        """(output as float64 array of the kernel's shape, status at 50 digits).

        Inputs are taken exactly as the doubles given; the output is the
        50-digit value rounded once to double.  On a non-OK status the output
        is whatever the program gives (possibly NaN), not NaN-filled."""
        ck = self.compiled(kernel)
        with mpmath.workdps(DIGITS):
            vals = [mpmath.mpf(float(v)) for v in p]
            for s in states:
                vals += [mpmath.mpf(float(v)) for v in np.asarray(s, dtype=float).reshape(-1)]
            try:
                out, chk = ck.fn(*vals)
            except (ZeroDivisionError, ValueError):
                return np.full(ck.output_shape, np.nan), _first_failing(ck, None)
            status = _first_failing(ck, chk)
            res = np.array([_to_float(v) for v in out], dtype=float)
        return res.reshape(ck.output_shape), status


def _to_float(v) -> float:
    if isinstance(v, mpmath.mpc):
        return float("nan") if v.imag != 0 else float(v.real)
    return float(v)


def _first_failing(ck: CompiledKernel, chk) -> int:
    """The status of the first failing check (a NaN or complex value fails), or OK."""
    if chk is None:
        return ck.check_statuses[0]
    k = 0
    for size, threshold, status in zip(ck.check_sizes, ck.check_thresholds, ck.check_statuses):
        for v in chk[k:k + size]:
            if isinstance(v, mpmath.mpc) or mpmath.isnan(v) or not v >= threshold:
                return status
        k += size
    return OK


#: Smallest size an error is measured against: DBL_MIN / 1e-6.  An output whose true
#: norm is below it is held to an absolute error of DBL_MIN, since a relative 1e-6
#: there asks for digits double does not have (J-dot q-dot at q-dot = 1e-321 is
#: 3e-643, which rounds to 0; a subnormal carries fewer than 52 bits).
UNDERFLOW_FLOOR = float(np.finfo(np.float64).tiny) / 1e-6


def relative_error(approx, exact, floor: float = 0.0) -> float:
    """Normwise relative error ||approx - exact||_2 / max(||exact||_2, floor,
    UNDERFLOW_FLOOR) (inf if approx is not finite).  fk's plate position is
    measured against max(|x|, l_b): near x = 0 a sum of l_b-sized terms cannot be
    accurate relative to |x|."""
    a = np.asarray(approx, dtype=float).reshape(-1)
    e = np.asarray(exact, dtype=float).reshape(-1)
    if not np.all(np.isfinite(a)):
        return float("inf")
    size = max(float(np.linalg.norm(e)), floor, UNDERFLOW_FLOOR)
    return float(np.linalg.norm(a - e)) / size


def angle_error(approx, exact) -> float:
    """Normwise error of angles modulo 2 pi, relative to max(||exact||, 1 rad):
    the (-pi, pi] wrap of ik may put a true -pi + 1e-300 at +pi."""
    a = np.asarray(approx, dtype=float).reshape(-1)
    e = np.asarray(exact, dtype=float).reshape(-1)
    if not np.all(np.isfinite(a)):
        return float("inf")
    d = np.remainder(a - e + np.pi, 2 * np.pi) - np.pi
    return float(np.linalg.norm(d) / max(np.linalg.norm(e), 1.0))


__all__ = ["DIGITS", "KernelTruth", "compile_kernel", "relative_error", "angle_error", "TOL",
           "UNDERFLOW_FLOOR"]
