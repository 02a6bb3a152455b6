"""Contenders (d), from Python: the emitted NumPy module per call and batched,
``sympy.lambdify`` without CSE, and a CasADi ``Function`` call.

Per-call contenders run on the same states, interleaved over repetitions
(the order rotates); each is warmed up first.  lambdify gets the kernel's
outputs with every program step substituted, as a user who lambdifies the
model's expressions would; where that tree is too large to print in
reasonable time its size is reported instead.
"""

from __future__ import annotations

import time

import numpy as np
import sympy as sp

from . import specs, states
from .ctiming import Spread

LAMBDIFY_MAX_NODES = 50_000
KERNEL_INPUTS = {"ik": ("x",), "fk": ("q",), "jacobian": ("q", "x"),
                 "jacobian_inverse": ("q", "x"), "jdot_qdot": ("q", "x", "qd"),
                 "mass_matrix": ("q", "x"), "coriolis": ("q", "x", "qd"),
                 "coriolis_matrix": ("q", "x", "qd"), "gravity": ("q", "x"),
                 "inverse_dynamics": ("q", "qd", "qdd"), "forward_dynamics": ("q", "qd", "tau")}


def substituted_outputs(spec) -> list[sp.Expr]:
    """The outputs with every step substituted (no CSE): a DAG in memory, a tree in print."""
    subs: dict[sp.Symbol, sp.Expr] = {}
    for sym, expr in spec.steps:
        subs[sym] = expr.xreplace(subs)
    return [sp.sympify(o).xreplace(subs) for o in spec.output_exprs]


def tree_size(exprs) -> int:
    """Nodes of the expressions printed as trees (shared subtrees counted every time)."""
    memo: dict[sp.Basic, int] = {}

    def size(e: sp.Basic) -> int:
        if e not in memo:
            memo[e] = 1 + sum(size(a) for a in e.args)
        return memo[e]

    return sum(size(e) for e in exprs)


def lambdified(spec, max_nodes: int = LAMBDIFY_MAX_NODES):
    """(callable(p, *vectors) -> list, tree size) or (None, tree size) when too large."""
    outs = substituted_outputs(spec)
    nodes = tree_size(outs)
    if nodes > max_nodes:
        return None, nodes
    args = [list(syms) for syms in spec.input_symbols]
    return sp.lambdify(args, outs, modules="math", cse=False), nodes


def _time_calls(fn, calls) -> float:
    """ns per call of fn over the prepared argument tuples."""
    t0 = time.perf_counter()
    for args in calls:
        fn(*args)
    return 1e9 * (time.perf_counter() - t0) / len(calls)


def per_call(contenders: dict[str, tuple], reps: int) -> dict[str, Spread]:
    """Interleaved repetitions of every contender: name -> (fn, calls)."""
    names = list(contenders)
    for fn, calls in contenders.values():
        _time_calls(fn, calls[: max(1, len(calls) // 10)])  # warm-up
    ns: dict[str, list[float]] = {n: [] for n in names}
    for r in range(reps):
        for k in range(len(names)):
            name = names[(k + r) % len(names)]
            ns[name].append(_time_calls(*contenders[name]))
    return {n: Spread.of(v) for n, v in ns.items()}


def _vectors(st: states.States, names, n: int) -> list[tuple[np.ndarray, ...]]:
    arrays = {"q": st.q, "x": st.x, "qd": st.qd, "qdd": st.qdd, "tau": st.tau}
    return [tuple(np.array(arrays[a][i]) for a in names) for i in range(n)]


def kernel_contenders(spec, fun, model, p, vecs, max_nodes: int):
    """The per-call contenders of one kernel, all on the same states."""
    lam, nodes = lambdified(spec, max_nodes)
    pl = list(p)
    contenders = {"numpy": (getattr(model, spec.name), [(p, *v) for v in vecs]),
                  "casadi": (fun, [(np.array(pl), *v) for v in vecs])}
    if lam is not None:
        contenders["lambdify"] = (lam, [(pl, *[list(a) for a in v]) for v in vecs])
    return contenders, nodes


BATCH_CHUNK = 10_000


def batch(model, p, n: int, seed: int) -> tuple[float, float]:
    """(seconds in one call, seconds in chunks of BATCH_CHUNK states) of inverse_dynamics
    on n states (median of 3 each, alternating)."""
    st = states.sample(model, p, min(n, 20_000), seed + 1)
    reps = -(-n // st.n)
    q, qd, qdd = (np.tile(a, (reps, 1))[:n] for a in (st.q, st.qd, st.qdd))
    whole, chunked = [], []
    for _ in range(3):
        t0 = time.perf_counter()
        model.inverse_dynamics(p, q, qd, qdd)
        whole.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        for lo in range(0, n, BATCH_CHUNK):
            model.inverse_dynamics(p, q[lo:lo + BATCH_CHUNK], qd[lo:lo + BATCH_CHUNK],
                                   qdd[lo:lo + BATCH_CHUNK])
        chunked.append(time.perf_counter() - t0)
    return float(np.median(whole)), float(np.median(chunked))


def section(cfg, work, model, res) -> list[str]:
    spec_model, funs = specs.model_spec(), specs.lowered()
    st = states.sample(model, cfg.robot, cfg.py_calls, cfg.seed + 7)
    rows = []
    for spec in spec_model.kernels:
        if spec.name not in KERNEL_INPUTS:
            continue
        vecs = _vectors(st, KERNEL_INPUTS[spec.name], cfg.py_calls)
        contenders, nodes = kernel_contenders(spec, funs[spec.name], model, cfg.robot, vecs,
                                              cfg.lambdify_max_nodes)
        spreads = per_call(contenders, cfg.py_reps)
        if cfg.lambdify_max_nodes < nodes <= cfg.lambdify_slow_max_nodes:
            spreads["lambdify_slow"] = slow_lambdify(spec, vecs[:SLOW_CALLS], cfg.robot)
        rows.append((spec.name, spreads, nodes))
    return render(rows, res, cfg, *batch(model, cfg.robot, cfg.batch_states, cfg.seed))


SLOW_CALLS = 10


def slow_lambdify(spec, vecs, p) -> tuple[float, float]:
    """(seconds to build, ns per call over a few calls) of a large lambdify: one pass,
    no interleaving (a call takes milliseconds)."""
    t0 = time.perf_counter()
    fn, _ = lambdified(spec, max_nodes=10 ** 9)
    built = time.perf_counter() - t0
    calls = [(list(p), *[list(a) for a in v]) for v in vecs]
    return built, _time_calls(fn, calls)


def _vs_c(s: Spread | None, c_ns: float | None) -> str:
    if s is None:
        return "—"
    text = f"{s.median / 1000:.1f} [{s.q1 / 1000:.1f}–{s.q3 / 1000:.1f}]"
    return text + (f" ({s.median / c_ns:.0f}×)" if c_ns else "")


def render(rows, res, cfg, sec: float, chunked: float) -> list[str]:
    lines = ["## From Python: µs per call (× the emitted C kernel's median)", "",
             f"{cfg.py_calls} states per repetition, {cfg.py_reps} interleaved repetitions. "
             "NumPy: the emitted module with shape-(3,) arrays; lambdify: `sympy.lambdify("
             "..., modules='math', cse=False)` of the outputs with every step substituted; "
             "CasADi: the lowered SX `Function` (outputs and checks) called with NumPy arrays.",
             "", "| kernel | NumPy per call | lambdify, no CSE | expression tree nodes | CasADi Function |",
             "|---|---|---|---|---|"]
    for name, spreads, nodes in rows:
        c = res.c.spread(name, "emitted") if res.c else None
        c_ns = c.median if c else None
        if "lambdify" in spreads:
            lam = _vs_c(spreads["lambdify"], c_ns)
        elif "lambdify_slow" in spreads:
            built, ns = spreads["lambdify_slow"]
            lam = (f"{ns / 1000:.0f} ({ns / c_ns:.0f}×), {SLOW_CALLS} calls; lambdify took "
                   f"{built:.0f} s" if c_ns else f"{ns / 1000:.0f}")
        else:
            lam = f"not printed (> {cfg.lambdify_slow_max_nodes:,} nodes)"
        lines.append(f"| `{name}` | {_vs_c(spreads['numpy'], c_ns)} | {lam} | {nodes:,} | "
                     f"{_vs_c(spreads['casadi'], c_ns)} |")
    c = res.c.spread("inverse_dynamics", "emitted") if res.c else None
    n = cfg.batch_states
    vs_c = (lambda sec: f", {1e9 * sec / n / c.median:.1f}× the emitted C per call") if c else \
        (lambda sec: "")
    best = min(sec, chunked) * 1e6 / n
    res.targets["NumPy batch, 10⁶ inverse-dynamics states < 1 s"] = (
        f"{best:.2f} s {'met' if best < 1 else '**not met**'} (best of one call and chunks, "
        f"scaled to 10⁶)")
    lines += ["", f"NumPy batch, `inverse_dynamics` (FK included) on {n:,} states: in one call "
              f"{sec:.3f} s ({1e9 * sec / n:.0f} ns per state{vs_c(sec)}); in chunks of "
              f"{BATCH_CHUNK:,} states {chunked:.3f} s ({1e9 * chunked / n:.0f} ns per state"
              f"{vs_c(chunked)}). Median of 3; target: 10⁶ states under 1 s."]
    return lines
