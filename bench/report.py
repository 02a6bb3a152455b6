"""The Markdown report (bench/results.md): one section per part of the benchmark."""

from __future__ import annotations

from .ctiming import CTimings, Spread

C_CONTENDERS = (("handwritten", "hand-written C"), ("paper", "paper's numeric method"),
                ("sympy", "SymPy ccode + cse"))
TARGETS = {"inverse_dynamics": 0.8}  # emitted / hand-written, issue 7; every other kernel 1.0


def _ratio(t: CTimings, kernel: str, contender: str) -> Spread | None:
    """emitted / contender per repetition: below 1, the emitted kernel is faster."""
    r = t.ratio(kernel, contender, "emitted")
    return None if r is None else Spread(1 / r.median, 1 / r.q3, 1 / r.q1)


def _cell(s: Spread | None, digits: int = 1) -> str:
    return "—" if s is None else s.fmt(digits)


def _ops(ops: dict[str, int] | None) -> str:
    if not ops:
        return "—"
    return f"{ops['total']} ({ops['add']}/{ops['mul']}/{ops['div']}/{ops['sqrt']}/{ops['trig']})"


def c_table(t: CTimings, ops: dict[str, dict[str, int]]) -> list[str]:
    """ns per call and the ratios emitted ÷ contender, median [interquartile range]."""
    head = ["kernel", "ops total (+/×/÷/√/trig)", "emitted ns"]
    for _, label in C_CONTENDERS:
        head += [f"{label} ns", f"emitted ÷ {label.split()[0]}"]
    head.append("target (emitted ÷ hand)")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for kernel in t.kernels():
        row = [f"`{kernel}`", _ops(ops.get(kernel)), _cell(t.spread(kernel, "emitted"))]
        for contender, _ in C_CONTENDERS:
            row += [_cell(t.spread(kernel, contender)), _cell(_ratio(t, kernel, contender), 2)]
        target = TARGETS.get(kernel, 1.0)
        hand = _ratio(t, kernel, "handwritten")
        verdict = "" if hand is None else (" met" if hand.median <= target else " **not met**")
        row.append(f"≤ {target}{verdict}")
        lines.append("| " + " | ".join(row) + " |")
    return lines


def agreement_lines(t: CTimings) -> list[str]:
    worst: dict[str, float] = {}
    for (_, contender), (err, _, _) in t.agreement.items():
        if contender != "emitted":
            worst[contender] = max(worst.get(contender, 0.0), err)
    return [f"- {c}: worst max|diff| / max|emitted| over all kernels and states {e:.1e}"
            for c, e in sorted(worst.items())]


def machine_lines(rows: list[tuple[str, str]]) -> list[str]:
    return ["| | |", "|---|---|"] + [f"| {k} | {v} |" for k, v in rows]


def c_section(t: CTimings, ops, sizes: dict[str, int | None], flags: str) -> list[str]:
    size_txt = ", ".join(f"{k} {v / 1024:.1f} KiB" for k, v in sizes.items() if v)
    return [
        "## C kernels: ns per call",
        "",
        f"{t.states} seeded random states of the robot, every contender on the same states, "
        f"in a C loop; {t.reps} repetitions, interleaved (contender order rotates), after "
        "one warm-up pass each. Cells: median [interquartile range] over the repetitions; "
        "ratios are taken per repetition (contenders ran back to back), then reduced. "
        f"Compiler flags for every contender: `{flags}`, each source its own translation unit. "
        "Emitted kernels include the contract's parameter and input validation; the "
        "hand-written and paper contenders validate only reachability and singularity "
        "(a controller validates its parameters once); the SymPy contender has the emitted "
        "kernels' validation. The paper's method has no Christoffel matrix.",
        "",
        *c_table(t, ops),
        "",
        "Agreement with the emitted kernels (asserted by the harness before timing):",
        *agreement_lines(t),
        "",
        f"Compiled size (.text + .rodata, `-O2`): {size_txt}.",
        "",
    ]
