"""Contender (g): the emitted NumPy module against the C batch kernels called from
NumPy through ctypes (``deltagen.checking.native``, what ``Delta(native=True)``
uses), on the same 10^5 states in one call each.

The states are the bench's seeded ones (bench/states.py), repeated to 10^5;
both contenders are warmed up with one call, then timed REPS times each,
alternating; the ratio is taken per repetition.  Before timing the two must
agree to 1e-12 (relative, per state) with NaN in the same states.
"""

from __future__ import annotations

import time

import numpy as np

from . import states
from .ctiming import Spread

KERNELS = ("inverse_dynamics", "forward_dynamics")
STATES = 100_000
REPS = 5


def _inputs(s: states.States, name: str, n: int) -> tuple[np.ndarray, ...]:
    third = s.qdd if name == "inverse_dynamics" else s.tau
    reps = -(-n // s.n)
    return tuple(np.ascontiguousarray(np.tile(a, (reps, 1))[:n]) for a in (s.q, s.qd, third))


def measure(cfg, model, n: int):
    """{kernel: (numpy seconds per call, C seconds per call)} over REPS alternating."""
    from deltagen.checking.native import native_model

    native = native_model("delta_model")
    if native is None:
        return None
    s = states.sample(model, cfg.robot, min(cfg.c_states, 4000), cfg.seed)
    out = {}
    for name in KERNELS:
        args = _inputs(s, name, n)
        want = getattr(model, name)(cfg.robot, *args)
        got, _ = native.call(name, cfg.robot, *args)
        ok = ~np.isnan(want).any(axis=1)
        err = np.linalg.norm(got[ok] - want[ok], axis=1) / np.linalg.norm(want[ok], axis=1)
        if not (np.array_equal(np.isnan(got), np.isnan(want)) and err.max() <= 1e-12):
            raise AssertionError(f"{name}: the C batch differs from NumPy by {err.max():.1e}")
        times = {"numpy": [], "c": []}
        for rep in range(REPS):
            for who in (("numpy", "c") if rep % 2 == 0 else ("c", "numpy")):
                t0 = time.perf_counter()
                if who == "numpy":
                    getattr(model, name)(cfg.robot, *args)
                else:
                    native.call(name, cfg.robot, *args)
                times[who].append(time.perf_counter() - t0)
        out[name] = (np.asarray(times["numpy"]), np.asarray(times["c"]))
    return out


def section(cfg, work, model, res) -> list[str]:
    n = min(STATES, cfg.batch_states)
    head = ["### NumPy through the C batch kernels (ctypes)", ""]
    timings = measure(cfg, model, n)
    if timings is None:
        return head + ["Skipped: no C compiler on PATH (NumPy stays the path)."]
    lines = head + [f"{n} states in one call each, {REPS} repetitions alternating; values "
                    "agree to 1e-12 with NaN in the same states.", "",
                    "| kernel | NumPy ms | C batch ms | NumPy ÷ C |", "|---|---|---|---|"]
    for name, (t_np, t_c) in timings.items():
        lines.append(f"| `{name}` | {Spread.of(1e3 * t_np).fmt()} | {Spread.of(1e3 * t_c).fmt()} "
                     f"| {Spread.of(t_np / t_c).fmt(1)} |")
    return lines
