"""One control tick, side by side in one binary (bench/csrc/control_tick.c):
the fused ``delta_control_terms`` against ``delta_inverse_dynamics`` alone and
against the five separate calls it replaces, the controller cycle of
examples/controller on the fused kernel against the same cycle on the separate
kernels, and the real-loop controller's tick (delta_loop.h: ``dl_tick`` and
``dl_tick_online``) with the spread of single ticks."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from . import build, ctiming

KERNEL = "control_tick"
CONTROLLER = build.REPO_DIR / "examples" / "controller"
#: (contender, base, target of the ratio contender / base, what it means)
TARGETS = (
    ("fused", "inverse_dynamics", 1.3,
     "`control_terms` ÷ `inverse_dynamics` alone"),
    ("fused", "separate", 0.5,
     "`control_terms` ÷ fk + jacobian + mass_matrix + coriolis + gravity"),
    ("ctrl_fused", "ctrl_separate", 0.5,
     "controller cycle (examples/controller) on `control_terms` ÷ on fk + mass_matrix"),
)
#: max |diff| / max |fused| the separate calls may differ by (same expressions)
AGREEMENT = 1e-14
LOOP_SOURCES = ("delta_controller.c", "delta_loop.c", "delta_online.c", "delta_jerk.c")
LOOP_CONTENDERS = ("loop_tick", "loop_online")
_TICKS = re.compile(r"^ticks control_tick (\w+) (\d+)" + r" ([\d.]+)" * 5 + "$", re.M)


@dataclass(frozen=True)
class SingleTicks:
    """ns of single ticks, each timed alone: n ticks, percentiles 50/90/99/99.9 and max."""

    n: int
    p50: float
    p90: float
    p99: float
    p999: float
    max: float


@dataclass(frozen=True)
class TickTimings:
    """The chunked timings (ctiming.CTimings) and the single-tick spread of the loop
    contenders."""

    chunked: ctiming.CTimings
    single: dict[str, SingleTicks]


def build_tick(work: Path, emitted: Path, opt: str = build.OPT) -> Path:
    """The control-tick harness linked with the emitted model's object and the
    controllers of examples/controller."""
    objs = [build.compile_object(CONTROLLER / src, work / src.replace(".c", ".o"),
                                 [build.GENERATED_C, CONTROLLER], opt) for src in LOOP_SOURCES]
    exe = work / "control_tick"
    build.run([build.compiler(), *build.flags(opt), f"-I{build.GENERATED_C}", f"-I{CONTROLLER}",
               str(build.CSRC / "control_tick.c"), str(emitted), *map(str, objs), "-o", str(exe),
               "-lm"])
    return exe


def run_tick(exe: Path, states_file: Path, reps: int) -> TickTimings:
    """Run the harness; raise if the fused results differ from the separate ones, the
    real-loop tick from the controller cycle, or a real-loop tick was not OK."""
    out = build.run([str(exe), str(states_file), str(reps)]).stdout
    t = ctiming.parse(out)
    for (_, contender), (err, mismatch, not_ok) in t.agreement.items():
        if mismatch or not_ok or not err <= AGREEMENT:
            raise AssertionError(f"control tick: {contender} differs from its reference by "
                                 f"{err:.2e} (limit {AGREEMENT:.0e}), {mismatch} status "
                                 f"mismatches, {not_ok} states or ticks not OK")
    single = {m.group(1): SingleTicks(int(m.group(2)), *map(float, m.groups()[2:]))
              for m in _TICKS.finditer(out)}
    if set(single) != set(LOOP_CONTENDERS):
        raise AssertionError(f"control tick: single-tick records for {sorted(single)}, "
                             f"expected {list(LOOP_CONTENDERS)}")
    return TickTimings(t, single)


def verdicts(timings: TickTimings) -> dict[str, str]:
    """Each target: the measured ratio (median [IQR] over the repetitions) and met or not."""
    t, out = timings.chunked, {}
    for contender, base, target, what in TARGETS:
        r = t.ratio(KERNEL, contender, base)
        if r is None:
            continue
        state = "met" if r.median <= target else "not met"
        out[f"{what} ≤ {target}×"] = f"{r.fmt(2)}× ({state})"
    return out


def section(timings: TickTimings) -> list[str]:
    """The Markdown rows: ns per tick of every contender, the ratios, and the
    single-tick spread of the real-loop controller."""
    t = timings.chunked
    lines = ["## One control tick (fused kernel)", "",
             f"bench/csrc/control_tick.c, {t.states} states × {t.reps} repetitions, every "
             "contender timed chunk by chunk in turn in one binary; ns per tick, median "
             "[interquartile range] over the repetitions; ratios per repetition. The fused "
             "and separate results agree to "
             f"{max(e for e, _, _ in t.agreement.values()):.1e} (relative). `loop_tick` is "
             "one `dl_tick` of the real-loop controller (ff-dyn-shift, decoupled, saturation, "
             "velocity filter, fault checks), `loop_online` one `dl_tick_online` (the same "
             "plus the jerk-limited reference at t and t + T_m through ik, jacobian_inverse "
             "and jdot_qdot).", "",
             "| contender | ns (throughput) | ns (latency) |", "|---|---|---|"]
    for contender in ("fused", "separate", "inverse_dynamics", "ctrl_fused", "ctrl_separate",
                      *LOOP_CONTENDERS):
        cells = [t.spread(KERNEL, contender, latency) for latency in (False, True)]
        lines.append(f"| {contender} | " + " | ".join("—" if c is None else c.fmt()
                                                     for c in cells) + " |")
    lines += ["", "| ratio | target | throughput | latency |", "|---|---|---|---|"]
    for contender, base, target, what in TARGETS:
        cells = [t.ratio(KERNEL, contender, base, latency) for latency in (False, True)]
        lines.append(f"| {what} | ≤ {target} | " + " | ".join(
            "—" if c is None else c.fmt(2) for c in cells) + " |")
    lines += ["", "Single ticks of the real-loop controller, each timed alone (clock reads "
              "included), over every state and repetition: the spread a fixed-period loop sees.",
              "", "| contender | ticks | p50 ns | p90 ns | p99 ns | p99.9 ns | max ns |",
              "|---|---:|---:|---:|---:|---:|---:|"]
    for name in LOOP_CONTENDERS:
        st = timings.single[name]
        lines.append(f"| {name} | {st.n} | {st.p50:.0f} | {st.p90:.0f} | {st.p99:.0f} | "
                     f"{st.p999:.0f} | {st.max:.0f} |")
    return lines + [""]
