"""One control tick, side by side in one binary (bench/csrc/control_tick.c):
the fused ``delta_control_terms`` against ``delta_inverse_dynamics`` alone and
against the five separate calls it replaces, and the controller cycle of
examples/controller on the fused kernel against the same cycle on the separate
kernels."""

from __future__ import annotations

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


def build_tick(work: Path, emitted: Path, opt: str = build.OPT) -> Path:
    """The control-tick harness linked with the emitted model's object."""
    ctrl = build.compile_object(CONTROLLER / "delta_controller.c", work / "delta_controller.o",
                                [build.GENERATED_C, CONTROLLER], opt)
    exe = work / "control_tick"
    build.run([build.compiler(), *build.flags(opt), f"-I{build.GENERATED_C}", f"-I{CONTROLLER}",
               str(build.CSRC / "control_tick.c"), str(emitted), str(ctrl), "-o", str(exe),
               "-lm"])
    return exe


def run_tick(exe: Path, states_file: Path, reps: int) -> ctiming.CTimings:
    """Run the harness; raise if the fused results differ from the separate ones."""
    t = ctiming.parse(build.run([str(exe), str(states_file), str(reps)]).stdout)
    for (_, contender), (err, mismatch, not_ok) in t.agreement.items():
        if mismatch or not_ok or not err <= AGREEMENT:
            raise AssertionError(f"control tick: {contender} differs from the fused kernel by "
                                 f"{err:.2e} (limit {AGREEMENT:.0e}), {mismatch} status "
                                 f"mismatches, {not_ok} states not OK")
    return t


def verdicts(t: ctiming.CTimings) -> dict[str, str]:
    """Each target: the measured ratio (median [IQR] over the repetitions) and met or not."""
    out = {}
    for contender, base, target, what in TARGETS:
        r = t.ratio(KERNEL, contender, base)
        if r is None:
            continue
        state = "met" if r.median <= target else "not met"
        out[f"{what} ≤ {target}×"] = f"{r.fmt(2)}× ({state})"
    return out


def section(t: ctiming.CTimings) -> list[str]:
    """The Markdown rows: ns per tick of every contender and the ratios."""
    lines = ["## One control tick (fused kernel)", "",
             f"bench/csrc/control_tick.c, {t.states} states × {t.reps} repetitions, every "
             "contender timed chunk by chunk in turn in one binary; ns per tick, median "
             "[interquartile range] over the repetitions; ratios per repetition. The fused "
             "and separate results agree to "
             f"{max(e for e, _, _ in t.agreement.values()):.1e} (relative).", "",
             "| contender | ns (throughput) | ns (latency) |", "|---|---|---|"]
    for contender in ("fused", "separate", "inverse_dynamics", "ctrl_fused", "ctrl_separate"):
        cells = [t.spread(KERNEL, contender, latency) for latency in (False, True)]
        lines.append(f"| {contender} | " + " | ".join("—" if c is None else c.fmt()
                                                     for c in cells) + " |")
    lines += ["", "| ratio | target | throughput | latency |", "|---|---|---|---|"]
    for contender, base, target, what in TARGETS:
        cells = [t.ratio(KERNEL, contender, base, latency) for latency in (False, True)]
        lines.append(f"| {what} | ≤ {target} | " + " | ".join(
            "—" if c is None else c.fmt(2) for c in cells) + " |")
    return lines + [""]
