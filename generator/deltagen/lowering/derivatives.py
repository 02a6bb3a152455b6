"""Derivatives for optimal control, by CasADi's algorithmic differentiation, and the
CasADi Functions of every kernel for a user's own tools.

Two kernels per model, built from the model's own inverse and forward dynamics:

    inverse_dynamics_derivatives(p, q, qd, qdd) -> D (3, 3, 3),
        D[0] = d tau / d q (N m/rad), D[1] = d tau / d q-dot (N m s/rad),
        D[2] = d tau / d q-ddot = M (kg m^2);
    forward_dynamics_derivatives(p, q, qd, tau) -> D (3, 3, 3),
        D[0] = d q-ddot / d q (1/s^2), D[1] = d q-ddot / d q-dot (1/s),
        D[2] = d q-ddot / d tau = M^-1 (1/(kg m^2)),

with D[k][i][j] = d out_i / d in_k,j; x = fk(q) inside, so d/dq is the total
derivative along the closure.  The base kernel is lowered to CasADi SX (the
same lowering as for the C code), differentiated by ``ca.jacobian``, and its
straight-line algorithm translated back into SymPy assignments, so that both
emitters print it like any other kernel.  The checks are the base kernel's.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Callable, Sequence

import casadi as ca
import sympy as sp

from . import sx as lowering
from ..specs.kernels import KernelSpec, ModelSpec, Port
from ..derivation.program import Program, Tolerances

#: A value used this many times or fewer is inlined into its user; more uses get a symbol.
INLINE_BELOW = 1
_BINARY: dict[int, Callable[[sp.Expr, sp.Expr], sp.Expr]] = {
    ca.OP_ADD: lambda a, b: a + b, ca.OP_SUB: lambda a, b: a - b,
    ca.OP_MUL: lambda a, b: a * b, ca.OP_DIV: lambda a, b: a / b,
    ca.OP_POW: lambda a, b: a ** b, ca.OP_CONSTPOW: lambda a, b: a ** b,
    ca.OP_ATAN2: sp.atan2,
}
_UNARY: dict[int, Callable[[sp.Expr], sp.Expr]] = {
    ca.OP_ASSIGN: lambda a: a, ca.OP_NEG: lambda a: -a, ca.OP_TWICE: lambda a: 2 * a,
    ca.OP_SQ: lambda a: a ** 2, ca.OP_INV: lambda a: 1 / a, ca.OP_SQRT: sp.sqrt,
    ca.OP_SIN: sp.sin, ca.OP_COS: sp.cos, ca.OP_TAN: sp.tan, ca.OP_ASIN: sp.asin,
    ca.OP_ACOS: sp.acos, ca.OP_ATAN: sp.atan, ca.OP_EXP: sp.exp, ca.OP_LOG: sp.log,
    ca.OP_FABS: sp.Abs, ca.OP_SIGN: sp.sign,
}


def _nodes(fun: ca.Function):
    """The algorithm as SSA nodes (op, arguments, payload) and the output node ids."""
    nodes, reg, outputs = [], {}, {}
    for k in range(fun.n_instructions()):
        op, ins, outs = fun.instruction_id(k), fun.instruction_input(k), fun.instruction_output(k)
        if op == ca.OP_OUTPUT:
            outputs[(outs[0], outs[1])] = reg[ins[0]]
            continue
        if op == ca.OP_INPUT:
            payload, args = (ins[0], ins[1]), ()
        elif op == ca.OP_CONST:
            payload, args = fun.instruction_constant(k), ()
        elif op in _UNARY:
            payload, args = None, (reg[ins[0]],)
        elif op in _BINARY:
            payload, args = None, (reg[ins[0]], reg[ins[1]])
        else:
            raise NotImplementedError(f"CasADi operation {op} in {fun.name()}")
        nodes.append((op, args, payload))
        reg[outs[0]] = len(nodes) - 1
    return nodes, outputs


def sx_program(fun: ca.Function, input_symbols: Sequence[Sequence[sp.Symbol]],
               prog: Program, prefix: str) -> list[list[sp.Expr]]:
    """Translate an SX Function into assignments of ``prog``; returns its outputs
    (one list of entries per output, dense).  Values used once are inlined, values
    used more often get a symbol ``{prefix}{k}``."""
    nodes, outputs = _nodes(fun)
    uses = [0] * len(nodes)
    for _, args, _ in nodes:
        for a in args:
            uses[a] += 1
    for node in outputs.values():
        uses[node] += 2
    value: list[sp.Expr] = []
    for k, (op, args, payload) in enumerate(nodes):
        if op == ca.OP_INPUT:
            expr = input_symbols[payload[0]][payload[1]]
        elif op == ca.OP_CONST:
            expr = sp.Float(payload, 17) if payload != int(payload) else sp.Integer(int(payload))
        elif op in _UNARY:
            expr = _UNARY[op](value[args[0]])
        else:
            expr = _BINARY[op](value[args[0]], value[args[1]])
        value.append(prog.define(f"{prefix}{k}", expr) if uses[k] > INLINE_BELOW else expr)
    result = []
    for i in range(fun.n_out()):
        entries = [sp.Integer(0)] * fun.nnz_out(i)
        for (oi, j), node in outputs.items():
            if oi == i:
                entries[j] = value[node]
        result.append(entries)
    return result


def derivative_kernel(base: KernelSpec, name: str, doc: str, port: Port) -> KernelSpec:
    """The Jacobian of ``base``'s output with respect to its three state inputs,
    as a kernel with the base's inputs and checks (but the base's ``cancellation``
    check, which bounds the error relative to the base's output, not to its
    derivatives); output (3, 3, 3), [k][i][j] = d out_i / d input_k,j."""
    fun = lowering.lower_kernel(base, f"{name}_base").function
    args = [ca.SX.sym(pt.name, pt.size) for pt in base.inputs]
    out = fun(*args)[0]
    blocks = [ca.densify(ca.jacobian(out, a)) for a in args[1:]]
    flat = ca.vertcat(*[ca.reshape(b.T, b.numel(), 1) for b in blocks])
    ad = ca.Function(name, args, [flat])
    prog = Program()
    prog._names.update(str(s) for s, _ in base.steps)
    entries = sx_program(ad, base.input_symbols, prog, "ad")[0]
    assert len(entries) == port.size, (name, len(entries))
    return replace(base, name=name, doc=doc, equation="CasADi AD of " + base.name,
                   outputs=(port,), steps=base.steps + tuple(prog.steps),
                   output_exprs=tuple(entries),
                   checks=tuple(c for c in base.checks if c.name != "cancellation"))


DTAU_PORT = Port("dtau", (3, 3, 3), "SI",
                 "[0] d tau/dq (N m/rad), [1] d tau/dq-dot (N m s/rad), [2] d tau/dq-ddot = M")
DQDD_PORT = Port("dqdd", (3, 3, 3), "SI",
                 "[0] d q-ddot/dq (1/s^2), [1] d q-ddot/dq-dot (1/s), [2] d q-ddot/dtau = M^-1")


def with_derivatives(model: ModelSpec, ports: tuple[Port, Port] = (DTAU_PORT, DQDD_PORT)
                     ) -> ModelSpec:
    """The model with ``inverse_dynamics_derivatives`` and ``forward_dynamics_derivatives``
    (``ports``: their output ports, whose docs carry the units of the model's joints)."""
    by_name = {k.name: k for k in model.kernels}
    extra = (
        derivative_kernel(by_name["inverse_dynamics"], "inverse_dynamics_derivatives",
                          "Partial derivatives of tau with respect to q, q-dot and q-ddot; "
                          "x = fk(q) inside.", ports[0]),
        derivative_kernel(by_name["forward_dynamics"], "forward_dynamics_derivatives",
                          "Partial derivatives of q-ddot with respect to q, q-dot and tau; "
                          "x = fk(q) inside.", ports[1]),
    )
    return replace(model, kernels=model.kernels + extra)


def extended(builder: Callable[[], ModelSpec],
             ports: tuple[Port, Port] = (DTAU_PORT, DQDD_PORT)) -> Callable[[], ModelSpec]:
    """A model builder whose model carries the derivative kernels too."""
    def build() -> ModelSpec:
        return with_derivatives(builder(), ports)
    build.__name__ = builder.__name__
    build.__doc__ = builder.__doc__
    return build


# ---------------------------------------------------------------- export
def casadi_functions(model: ModelSpec, tolerances: Tolerances = Tolerances()
                     ) -> dict[str, ca.Function]:
    """name -> CasADi Function of every kernel: inputs (p, state...), outputs
    (out, checks); out row-major, a state is valid where every check value is >=
    its threshold (see the kernel's checks).  Differentiable by CasADi (ca.jacobian,
    ca.Opti, nlpsol) like any SX Function."""
    return {lk.spec.name: lk.function
            for lk in lowering.lower_model(model, tolerances=tolerances)}
