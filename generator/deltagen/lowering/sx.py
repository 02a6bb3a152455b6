"""Lowering: SymPy kernel programs to CasADi SX Functions.

The program's assignments are converted in order; shared SymPy nodes map to
shared SX nodes (memoised), and CasADi's ``cse`` merges what is left.  The
Function of kernel ``name`` has inputs (p, ...) and one output per port of the
kernel (two or more), then the values of its checks.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import casadi as ca
import sympy as sp

from ..specs.kernels import KernelSpec, ModelSpec
from ..derivation.program import Tolerances, active_checks

_UNARY: dict[type, Callable[[ca.SX], ca.SX]] = {
    sp.sin: ca.sin, sp.cos: ca.cos, sp.tan: ca.tan, sp.acos: ca.acos, sp.asin: ca.asin,
    sp.atan: ca.atan, sp.exp: ca.exp, sp.log: ca.log, sp.Abs: ca.fabs, sp.sign: ca.sign,
}


class SympyToSX:
    """Converts SymPy expressions over known symbols to CasADi SX, memoised per node."""

    def __init__(self, env: dict[sp.Symbol, ca.SX]):
        self.env = dict(env)
        self._memo: dict[sp.Basic, ca.SX] = {}

    def __call__(self, expr: sp.Basic) -> ca.SX:
        hit = self._memo.get(expr)
        if hit is None:
            hit = self._convert(expr)
            self._memo[expr] = hit
        return hit

    def _convert(self, e: sp.Basic) -> ca.SX:
        if e.is_Symbol:
            if e not in self.env:
                raise KeyError(f"symbol {e} is used before it is assigned")
            return self.env[e]
        if e.is_Number or e in (sp.pi, sp.E):
            return ca.SX(float(e))
        if e.is_Number is False and e.is_number and not e.free_symbols:
            return ca.SX(float(sp.N(e, 30)))
        if isinstance(e, sp.Add):
            return _fold(ca.plus, [self(a) for a in e.args])
        if isinstance(e, sp.Mul):
            return self._mul(e)
        if isinstance(e, sp.Pow):
            return self._pow(e)
        if isinstance(e, (sp.Min, sp.Max)):
            return _fold(ca.fmin if isinstance(e, sp.Min) else ca.fmax, [self(a) for a in e.args])
        if isinstance(e, sp.atan2):
            return ca.atan2(self(e.args[0]), self(e.args[1]))
        if type(e) in _UNARY:
            return _UNARY[type(e)](self(e.args[0]))
        raise NotImplementedError(f"cannot lower {type(e).__name__}: {e}")

    def _mul(self, e: sp.Mul) -> ca.SX:
        num, den = [], []
        for a in e.args:
            if isinstance(a, sp.Pow) and a.exp.is_Integer and a.exp < 0:
                den.append(self(a.base ** -a.exp))
            else:
                num.append(self(a))
        top = _fold(ca.times, num) if num else ca.SX(1.0)
        return top / _fold(ca.times, den) if den else top

    def _pow(self, e: sp.Pow) -> ca.SX:
        base, ex = self(e.base), e.exp
        if ex == sp.Rational(1, 2):
            return ca.sqrt(base)
        if ex == sp.Rational(-1, 2):
            return 1 / ca.sqrt(base)
        if ex.is_Integer:
            n = int(ex)
            mag = _integer_power(base, abs(n))
            return 1 / mag if n < 0 else mag
        return base ** self(ex)


def _fold(op: Callable[[ca.SX, ca.SX], ca.SX], items: list[ca.SX]) -> ca.SX:
    acc = items[0]
    for item in items[1:]:
        acc = op(acc, item)
    return acc


def _integer_power(base: ca.SX, n: int) -> ca.SX:
    """base**n by squaring (n >= 1); x**2 becomes CasADi's sq."""
    if n == 1:
        return base
    if n == 2:
        return base * base
    half = _integer_power(base, n // 2)
    sq = half * half
    return sq * base if n % 2 else sq


def _shared_reciprocal(base: ca.SX) -> ca.SX:
    """1/base for a reciprocal that several products share, as 2/(2 base).

    CasADi rewrites x * (1/y) into x / y, which would turn one division and n
    multiplications into n divisions; a numerator other than 1 keeps the single
    division.  Scaling by 2 is exact, so the value is bit-identical to 1/base.
    """
    return ca.SX(2.0) / (2 * base)


@dataclass(frozen=True)
class LoweredKernel:
    """A kernel's CasADi Function: inputs (p, ...), outputs (one per port..., checks)."""

    spec: KernelSpec
    function: ca.Function


def lower_kernel(spec: KernelSpec, c_name: str,
                 tolerances: Tolerances = Tolerances()) -> LoweredKernel:
    """Build the CasADi Function of one kernel under the name ``c_name``.

    The tolerance symbols of the checks are bound to ``tolerances``; a check whose
    tolerance is None there is left out (the spec of the result holds the checks kept).
    """
    bindings = tolerances.bindings(spec.name)
    spec = replace(spec, checks=active_checks(spec.checks, bindings))
    inputs = [ca.SX.sym(port.name, port.size) for port in spec.inputs]
    env = {s: inputs[k][j] for k, syms in enumerate(spec.input_symbols)
           for j, s in enumerate(syms)}
    env.update({s: ca.SX(v) for s, v in bindings.items() if v is not None})
    conv = SympyToSX(env)
    for sym, expr in spec.steps:
        if isinstance(expr, sp.Pow) and expr.exp == -1:
            conv.env[sym] = _shared_reciprocal(conv(expr.base))
        else:
            conv.env[sym] = conv(expr)
    out = ca.vertcat(*[conv(e) for e in spec.output_exprs])
    chk = ca.vertcat(*[conv(v) for c in spec.checks for v in c.values])
    cuts = [0] + [sl.stop for sl in spec.output_slices] + [out.numel() + chk.numel()]
    parts = ca.vertsplit(ca.cse(ca.vertcat(out, chk)), cuts)
    names_in = [port.name for port in spec.inputs]
    names_out = [port.name for port in spec.outputs] + ["checks"]
    fun = ca.Function(c_name, inputs, parts, names_in, names_out)
    return LoweredKernel(spec, fun)


def lower_model(model: ModelSpec, prefix: str | None = None,
                tolerances: Tolerances = Tolerances()) -> tuple[LoweredKernel, ...]:
    """Every kernel of the model, named ``{prefix}_{kernel}_core`` (prefix: the model's)."""
    prefix = prefix or model.prefix
    return tuple(lower_kernel(k, f"{prefix}_{k.name}_core", tolerances) for k in model.kernels)
