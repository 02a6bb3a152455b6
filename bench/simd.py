"""The lane (SIMD) batch kernels at two sets of flags, side by side in one run.

The C harness (bench/csrc/harness.c) is built twice from the same sources, at
``-O2`` (x86-64 baseline: SSE2, 2 lanes) and at ``-O2 -march=x86-64-v3``
(AVX2 and FMA: 4 lanes), and the two executables run in turn, RUNS times
each, on the same states.  Within a run the harness times every kernel's
single call and its ``_batch`` form chunk by chunk, interleaved; a run's
ratio is the median over its repetitions.  The section gives, per flag set,
the median of the runs' ratios and their range (min–max over runs), with the
interquartile range within the first run.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from . import build, ctiming, states, sympy_c, specs, validation

FLAGS = ("-O2", "-O2 -march=x86-64-v3")
KERNELS = ("fk", "inverse_dynamics", "forward_dynamics")
TARGET = 3.0          # per-state throughput of _batch over the single call, at -O2 -march=x86-64-v3


def _harness(cfg, work: Path, opt: str) -> Path:
    work.mkdir(parents=True, exist_ok=True)
    _, sympy_src = sympy_c.write_sources(specs.model_spec(), work, validation.emitted_prelude())
    validation_src, _, _ = validation.replica_sources(work)
    objs = build.build_contenders(work, sympy_src, validation_src, opt)
    return build.link(work, build.CSRC / "harness.c", list(objs.paths.values()), "harness",
                      opt=opt)


def measure(cfg, work: Path, model, runs: int) -> dict[str, list[ctiming.CTimings]]:
    """The harness's timings per flag set, ``runs`` runs each, alternating."""
    st = states.sample(model, cfg.robot, cfg.c_states, cfg.seed)
    states_file = st.write(work / "simd_states.bin")
    exes = {opt: _harness(cfg, work / f"simd{k}", opt) for k, opt in enumerate(FLAGS)}
    out: dict[str, list[ctiming.CTimings]] = {opt: [] for opt in FLAGS}
    for _ in range(runs):
        for opt, exe in exes.items():
            out[opt].append(ctiming.run_harness(exe, states_file, cfg.c_reps, list(KERNELS)))
    return out


def _speedups(runs: list[ctiming.CTimings], kernel: str) -> tuple[list[float], ctiming.Spread]:
    """Per run, single call ÷ batch (median over repetitions); the first run's spread."""
    medians = [t.ratio(kernel, "emitted", "batch").median for t in runs]
    first = runs[0].ratio(kernel, "emitted", "batch")
    return medians, first


def section(cfg, work: Path, model, res) -> list[str]:
    runs = cfg.simd_runs
    timings = measure(cfg, work, model, runs)
    lines = ["### SIMD batch kernels", "",
             f"`_batch` against the single call, per state, both compiled with the flags of the "
             f"column; {runs} runs per flag set, alternating, {cfg.c_states} states × "
             f"{cfg.c_reps} repetitions each. Cells: single call ÷ `_batch` (the batch's "
             "speed-up), median of the runs [min–max over runs]; in parentheses the first "
             "run's interquartile range over repetitions, then ns per state of the single "
             "call and of `_batch` (first run, medians).", "",
             "| kernel | " + " | ".join(f"`{f}`" for f in FLAGS) + " |",
             "|---|" + "---|" * len(FLAGS)]
    for kernel in KERNELS:
        cells = []
        for opt in FLAGS:
            medians, first = _speedups(timings[opt], kernel)
            one, batch = (timings[opt][0].spread(kernel, c).median for c in ("emitted", "batch"))
            cells.append(f"{np.median(medians):.2f} [{min(medians):.2f}–{max(medians):.2f}] "
                         f"({first.q1:.2f}–{first.q3:.2f}; {one:.0f} → {batch:.0f} ns)")
        lines.append(f"| `{kernel}` | " + " | ".join(cells) + " |")
    if res is not None:
        for kernel in ("inverse_dynamics", "forward_dynamics"):
            medians, _ = _speedups(timings[FLAGS[-1]], kernel)
            worst = min(medians)
            res.targets[f"`{kernel}_batch` ≥ {TARGET:g}× the single call per state at "
                         f"`{FLAGS[-1]}`"] = (f"{np.median(medians):.2f}× (runs "
                                              f"{worst:.2f}–{max(medians):.2f}) "
                                              f"{'met' if worst >= TARGET else '**not met**'}")
    return lines
