"""Running the whole benchmark and writing bench/results.md.

The report is rewritten after every part, so the C ratios are on disk while
the slower parts still run.  ``Config.quick()`` is the test suite's setting:
a few states, few repetitions, no MuJoCo simulation and no generation timing.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from . import (build, ctiming, machine, native_bench, pinocchio_bench, pybench, report, simd,
               specs, states, sympy_c, tick, validation)

DEFAULT_ROBOT = (0.330, 0.125, 0.420, 1.055, 3.594, 0.0, 1.05, 3.696, 0.226, 0.626175,
                 2.0 / 3.0, 9.81)  # Autonox RL5 (robots/autonox_rl5.toml)
RESULTS = build.BENCH_DIR / "results.md"


@dataclass(frozen=True)
class Config:
    """Sizes of one benchmark run."""

    robot: tuple[float, ...] = DEFAULT_ROBOT
    robot_name: str = "autonox_rl5"
    c_states: int = 4000
    c_reps: int = 21
    py_calls: int = 300
    py_reps: int = 5
    batch_states: int = 1_000_000
    lambdify_max_nodes: int = 50_000          # interleaved per-call timing up to this size
    lambdify_slow_max_nodes: int = 400_000    # built and called a few times up to this size
    opt: str = build.OPT
    kernels: tuple[str, ...] = ()                # C kernels to time (empty: all)
    python: bool = True
    mujoco: bool = True
    generate_timing: bool = True
    simd_runs: int = 3                           # runs per flag set of the SIMD batch part (0: none)
    seed: int = 20261213
    smoke: bool = False                          # a smoke run: no speed target is judged

    @classmethod
    def quick(cls) -> "Config":
        """The test suite's run: checks that everything builds, runs and agrees; -O0
        because its timings mean nothing anyway (the report says which flags it used)."""
        return cls(c_states=64, c_reps=3, py_calls=5, py_reps=2, batch_states=2000,
                   lambdify_max_nodes=3000, lambdify_slow_max_nodes=3000, opt="-O0",
                   mujoco=False, generate_timing=False, simd_runs=0, smoke=True)


@dataclass
class Results:
    """Everything measured so far (parts not run yet are None)."""

    config: Config
    machine: list[tuple[str, str]]
    ops: dict[str, dict[str, int]]
    c: ctiming.CTimings | None = None
    tick: tick.TickTimings | None = None    # one control tick: fused kernel vs separate calls
    sizes: dict[str, int | None] | None = None
    functions: dict[str, dict[str, int]] | None = None
    validation_note: str = ""
    targets: dict[str, str] = field(default_factory=dict)  # speed target -> measured
    python: list[str] | None = None
    mujoco: list[str] | None = None
    pinocchio: list[str] | None = None
    native: list[str] | None = None
    simd: list[str] | None = None
    generate: list[str] | None = None


def operation_counts() -> dict[str, dict[str, int]]:
    """Operation count split of every lowered kernel (deltagen.lowering.opcount)."""
    from deltagen.lowering import opcount

    return {name: opcount.count_operations(fun) for name, fun in specs.lowered().items()}


def render(res: Results) -> str:
    cfg = res.config
    lines = ["# deltagen benchmark", "",
             "Written by `make bench` (bench/run.py). Numbers from one run on a shared "
             "machine: read the ratios, not the absolute times.", "",
             *report.machine_lines(res.machine), "",
             f"Robot: {cfg.robot_name}, p = {tuple(round(v, 6) for v in cfg.robot)}.", ""]
    lines += report.targets_section(res.c, res.targets, judged=not cfg.smoke)
    if res.c is not None:
        lines += report.c_section(res.c, res.ops, res.sizes or {},
                                  " ".join(build.flags(cfg.opt)), res.validation_note,
                                  judged=not cfg.smoke)
        lines += report.size_table(report.kernels(res.c), res.functions or {})
    if res.tick is not None:
        lines += tick.section(res.tick)
    for part in (res.simd, res.python, res.native, res.mujoco, res.pinocchio, res.generate):
        if part:
            lines += part + [""]
    return "\n".join(lines).rstrip() + "\n"


def summary(res: Results) -> dict:
    """Medians and ratios of the C part, machine-readable (written next to the report)."""
    if res.c is None:
        return {}
    kernels = {}
    for kernel in report.kernels(res.c):
        entry = {}
        for (k, contender), _ in res.c.ns.items():
            if k != kernel:
                continue
            entry[contender] = {"ns": res.c.spread(k, contender).median}
            if contender != "emitted":
                ratio = res.c.ratio(k, contender, "emitted")
                entry[contender]["contender_over_emitted"] = ratio.median
        entry["ops"] = res.ops.get(kernel)
        kernels[kernel] = entry
    ticks = {f"{c}_over_{b}": res.tick.chunked.ratio(tick.KERNEL, c, b).median
             for c, b, _, _ in tick.TARGETS} if res.tick is not None else {}
    if res.tick is not None:
        ticks.update({f"{name}_single_ns": vars(st) for name, st in res.tick.single.items()})
    return {"machine": dict(res.machine), "flags": " ".join(build.flags(res.config.opt)),
            "states": res.c.states, "reps": res.c.reps, "kernels": kernels,
            "control_tick": ticks}


def write(res: Results, out: Path) -> None:
    """The Markdown report, and its C part as JSON beside it (same name, .json)."""
    out.write_text(render(res), encoding="utf-8")
    out.with_suffix(".json").write_text(json.dumps(summary(res), indent=1) + "\n",
                                        encoding="utf-8")


def c_part(cfg: Config, work: Path, model) -> tuple[ctiming.CTimings, build.Objects]:
    """States, SymPy C, objects, harness: the C timings (agreement asserted)."""
    st = states.sample(model, cfg.robot, cfg.c_states, cfg.seed)
    states_file = st.write(work / "states.bin")
    _, sympy_src = sympy_c.write_sources(specs.model_spec(), work, validation.emitted_prelude())
    validation_src, have, how = validation.replica_sources(work)
    unvalidated = validation.unvalidated_source(work)
    objs = build.build_contenders(work, sympy_src, validation_src, cfg.opt, unvalidated)
    objs.notes["validation"] = how
    defines = (("HAVE_REPLICAS",) if set(have) == set(validation.KERNELS) else ()) + (
        ("HAVE_UNVALIDATED",) if unvalidated else ())
    exe = build.link(work, build.CSRC / "harness.c", list(objs.paths.values()), "harness",
                     opt=cfg.opt, defines=defines)
    return ctiming.run_harness(exe, states_file, cfg.c_reps, list(cfg.kernels)), objs


def _log(msg: str) -> None:
    print(f"[bench {time.strftime('%H:%M:%S')}] {msg}", file=sys.stderr, flush=True)


def main(cfg: Config = Config(), out: Path = RESULTS, work: Path | None = None) -> Results:
    """Run every part in turn; rewrite ``out`` after each."""
    from deltagen.checking.runtime import generated_model

    model = generated_model("delta_model")
    with tempfile.TemporaryDirectory(prefix="deltagen-bench-") as tmp:
        work = work or Path(tmp)
        _log("operation counts")
        res = Results(cfg, machine.description(), operation_counts())
        _log(f"C kernels: {cfg.c_states} states x {cfg.c_reps} repetitions")
        res.c, objs = c_part(cfg, work, model)
        res.sizes, res.functions = objs.sizes, objs.functions
        res.validation_note = objs.notes.get("validation", "")
        write(res, out)
        _log(f"control tick: {cfg.c_states} states x {cfg.c_reps} repetitions")
        exe = tick.build_tick(work, objs.paths["emitted"], cfg.opt)
        res.tick = tick.run_tick(exe, work / "states.bin", cfg.c_reps)
        res.targets.update(tick.verdicts(res.tick))
        write(res, out)
        for name, part in _later_parts(cfg):
            _log(name)
            setattr(res, name, part(cfg, work, model, res))
            write(res, out)
    _log(f"wrote {out}")
    return res


def _later_parts(cfg: Config):
    """(attribute, function) of the parts after the C timings that the config asks for."""
    parts = [("simd", simd.section)] if cfg.simd_runs else []
    if cfg.python:
        parts += [("python", pybench.section), ("native", native_bench.section),
                  ("pinocchio", pinocchio_bench.section)]
    if cfg.mujoco:
        from . import mujoco_bench
        parts.append(("mujoco", mujoco_bench.section))
    if cfg.generate_timing:
        from . import gentime
        parts.append(("generate", gentime.section))
    return parts
