"""Operation counts of lowered kernels, read off the CasADi SX algorithm."""

from __future__ import annotations

from collections import Counter

import casadi as ca

CATEGORIES = ("add", "mul", "div", "sqrt", "trig", "other")
_KIND = {
    ca.OP_ADD: "add", ca.OP_SUB: "add", ca.OP_NEG: "add",
    ca.OP_MUL: "mul", ca.OP_SQ: "mul", ca.OP_TWICE: "mul",
    ca.OP_DIV: "div", ca.OP_INV: "div",
    ca.OP_SQRT: "sqrt",
    ca.OP_SIN: "trig", ca.OP_COS: "trig", ca.OP_TAN: "trig", ca.OP_ATAN2: "trig",
    ca.OP_ACOS: "trig", ca.OP_ASIN: "trig", ca.OP_ATAN: "trig",
}
_FREE = {ca.OP_INPUT, ca.OP_OUTPUT, ca.OP_CONST, ca.OP_PARAMETER}


def count_operations(fun: ca.Function) -> dict[str, int]:
    """Floating-point operations of an SX Function by kind, plus their ``total``."""
    counts: Counter[str] = Counter({c: 0 for c in CATEGORIES})
    for k in range(fun.n_instructions()):
        op = fun.instruction_id(k)
        if op not in _FREE:
            counts[_KIND.get(op, "other")] += 1
    result = {c: counts[c] for c in CATEGORIES}
    result["total"] = sum(result.values())
    return result
