"""The Markdown report (bench/results.md): one section per part of the benchmark."""

from __future__ import annotations

import numpy as np

from .ctiming import CTimings, Spread

C_CONTENDERS = (("handwritten", "hand-written C"), ("paper", "paper's numeric method"),
                ("sympy", "SymPy ccode + cse"))
TARGETS = {"inverse_dynamics": 0.8}  # emitted / hand-written; every other kernel 1.0
VALIDATION = "validation"  # contender timed beside inverse dynamics: the wrapper's checks alone
FLOOR = "trig_floor"       # contender timed beside inverse dynamics: sin and cos alone
PSEUDO = ("contract_checks", "trig_floor")


def kernels(t: CTimings) -> list[str]:
    return [k for k in t.kernels() if k not in PSEUDO]


def validation_line(t: CTimings, how: str = "") -> str:
    """What the contract's validation and the unavoidable sin/cos cost, as shares of the
    emitted inverse dynamics (timed chunk by chunk beside it)."""
    kernel = "inverse_dynamics"
    val, floor = t.spread(kernel, VALIDATION), t.spread(kernel, FLOOR)
    val_share, floor_share = (t.ratio(kernel, c, "emitted") for c in (VALIDATION, FLOOR))
    if val is None or floor is None or val_share is None or floor_share is None:
        return ""
    how = f"; {how}" if how else ""
    return (f"Parts of the time, timed chunk by chunk beside `inverse_dynamics`: the "
            f"contract's validation alone (the wrapper's parameter rules, input finiteness, "
            f"status and NaN store without the model{how}; alone it cannot overlap with "
            f"the model, so this bounds its share from above) {val.fmt()} ns per call, "
            f"{val_share.fmt(2)} of the emitted `inverse_dynamics`; sin and cos of the three "
            f"joint angles alone (one sincos each, needed by every kernel of q) "
            f"{floor.fmt()} ns, {floor_share.fmt(2)}.")


def _ratio(t: CTimings, kernel: str, contender: str, latency: bool = False) -> Spread | None:
    """emitted / contender per repetition: below 1, the emitted kernel is faster."""
    r = t.ratio(kernel, contender, "emitted", latency)
    return None if r is None else Spread(1 / r.median, 1 / r.q3, 1 / r.q1)


def _cell(s: Spread | None, digits: int = 1) -> str:
    return "—" if s is None else s.fmt(digits)


def _ops(ops: dict[str, int] | None) -> str:
    if not ops:
        return "—"
    other = f", {ops['other']} other" if ops.get("other") else ""
    return (f"{ops['total']} ({ops['add']}/{ops['mul']}/{ops['div']}/{ops['sqrt']}/"
            f"{ops['trig']}{other})")


def _verdict(t: CTimings, kernel: str, latency: bool) -> str:
    """The speed target and where the kernel stands: met, or the ns still to cut."""
    target = TARGETS.get(kernel, 1.0)
    ratio = _ratio(t, kernel, "handwritten", latency)
    hand, emitted = (t.spread(kernel, c, latency) for c in ("handwritten", "emitted"))
    if ratio is None or hand is None or emitted is None:
        return f"≤ {target}"
    if ratio.median <= target:
        return f"≤ {target} met"
    return f"≤ {target} **not met** (cut {emitted.median - target * hand.median:.0f} ns)"


def ops_fit_line(t: CTimings, ops: dict[str, dict[str, int]]) -> str:
    """Least-squares ns = a + b ops over the emitted kernels: the fixed cost and ns per op."""
    names = [k for k in kernels(t) if k in ops and t.spread(k, "emitted")]
    if len(names) < 3:
        return ""
    x = np.array([ops[k]["total"] for k in names], dtype=float)
    y = np.array([t.spread(k, "emitted").median for k in names])
    b, a = np.polyfit(x, y, 1)
    r2 = 1 - np.sum((y - (a + b * x)) ** 2) / np.sum((y - y.mean()) ** 2)
    return (f"Time against operation count over the emitted kernels (least squares): "
            f"ns ≈ {a:.0f} + {b:.2f} × ops (R² = {r2:.2f}); the constant is what every "
            "kernel pays whatever its size (validation, sin/cos, call).")


def c_table(t: CTimings, ops: dict[str, dict[str, int]], latency: bool = False,
            judged: bool = True) -> list[str]:
    """ns per call and the ratios emitted ÷ contender, median [interquartile range];
    the target column says "not judged" unless ``judged``."""
    head = ["kernel", "ops total (+/×/÷/√/trig)", "emitted ns"]
    for _, label in C_CONTENDERS:
        head += [f"{label} ns", f"emitted ÷ {label.split()[0]}"]
    head.append("target (emitted ÷ hand)")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for kernel in kernels(t):
        row = [f"`{kernel}`", _ops(ops.get(kernel)),
               _cell(t.spread(kernel, "emitted", latency))]
        for contender, _ in C_CONTENDERS:
            row += [_cell(t.spread(kernel, contender, latency)),
                    _cell(_ratio(t, kernel, contender, latency), 2)]
        row.append(_verdict(t, kernel, latency) if judged else "not judged (smoke run)")
        lines.append("| " + " | ".join(row) + " |")
    return lines


def variants_table(t: CTimings) -> list[str]:
    """Batch (one call over all states) and single precision against the per-call double kernels."""
    if not any(c in ("batch", "float") for _, c in t.ns):
        return ["(the emitted code has neither batch kernels nor a `deltaf_` variant)"]
    lines = ["| kernel | emitted per call ns | `_batch` ns per state | batch ÷ per call "
             "| `deltaf_` (float) ns | float ÷ double | float's max rel. difference |",
             "|---|---|---|---|---|---|---|"]
    for kernel in kernels(t):
        ratios = [t.ratio(kernel, c, "emitted") for c in ("batch", "float")]
        err = t.agreement.get((kernel, "float"))
        lines.append(f"| `{kernel}` | {_cell(t.spread(kernel, 'emitted'))} | "
                     f"{_cell(t.spread(kernel, 'batch'))} | {_cell(ratios[0], 2)} | "
                     f"{_cell(t.spread(kernel, 'float'))} | {_cell(ratios[1], 2)} | "
                     f"{'—' if err is None else f'{err[0]:.1e}'} |")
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


def c_section(t: CTimings, ops, sizes: dict[str, int | None], flags: str,
              validation_how: str = "", judged: bool = True) -> list[str]:
    size_txt = ", ".join(f"{k} {v / 1024:.1f} KiB" for k, v in sizes.items()
                         if v and k not in PSEUDO)
    return [
        "## C kernels: ns per call",
        "",
        f"{t.states} seeded random states of the robot, every contender on the same states, "
        f"in a C loop; {t.reps} repetitions after a warm-up one. Within a repetition the "
        "states go in chunks of 250, each chunk timed for every contender in turn (order "
        "rotating), and the repetition's ns per call is the median over its chunks (drops "
        "the chunks in which the shared machine preempted the harness). Cells: median "
        "[interquartile range] over the repetitions; ratios are taken per repetition, then "
        "reduced. "
        f"Compiler flags for every contender: `{flags}`, each source its own translation unit. "
        "Emitted kernels include the contract's parameter and input validation; the "
        "hand-written and paper contenders validate only reachability and singularity "
        "(a controller validates its parameters once); the SymPy contender has the emitted "
        "kernels' validation. The paper's method has no Christoffel matrix.",
        "",
        *c_table(t, ops, judged=judged),
        "",
        "### Latency: every call waits for the previous one",
        "",
        "The same, but each call's input address depends on the previous call's output, "
        "so calls cannot overlap in the CPU: the time a controller waits for one result.",
        "",
        *(c_table(t, ops, latency=True, judged=judged) if t.latency else ["(not measured)"]),
        "",
        validation_line(t, validation_how),
        "",
        ops_fit_line(t, ops),
        "",
        "Agreement with the emitted kernels (asserted by the harness before timing):",
        *agreement_lines(t),
        "",
        f"Compiled size (.text + .rodata, `{' '.join(flags.split()[3:])}`): {size_txt}.",
        "",
        "### Batch kernels and single precision",
        "",
        "Same states and repetitions; `_batch` is one call per chunk of 250 states. The float "
        "kernels get the states rounded to float; their difference is relative to the "
        "largest double output of the kernel over all states.",
        "",
        *variants_table(t),
        "",
    ]


SIZE_PREFIX = {"emitted": "delta_", "handwritten": "hw_", "paper": "paper_", "sympy": "sy_",
               "float": "deltaf_"}


def size_table(names: list[str], functions: dict[str, dict[str, int]]) -> list[str]:
    """Bytes of each kernel's public function per contender (helpers the compiler did
    not inline are not counted)."""
    present = [c for c in SIZE_PREFIX if functions.get(c)]
    if not present:
        return []
    lines = ["### Code size per kernel", "",
             "Bytes of each kernel's public function (`nm -S`, the flags above; static helpers that "
             "were not inlined are not counted, so the hand-written sizes are lower bounds).",
             "", "| kernel | " + " | ".join(present) + " |", "|---|" + "---|" * len(present)]
    for name in names:
        cells = [str(functions[c].get(SIZE_PREFIX[c] + name, "—")) for c in present]
        lines.append(f"| `{name}` | " + " | ".join(cells) + " |")
    return lines + [""]


def _without_validation(t: CTimings, kernel: str) -> str:
    """The emitted kernel without the contract's validation ÷ hand-written (measured)."""
    r = t.ratio(kernel, "unvalidated", "handwritten")
    if r is None:
        return ""
    return f"; the same kernel without the contract's validation: {r.fmt(2)}×"


def unvalidated_line(t: CTimings) -> str:
    """Every kernel's ratio to the hand-written code with and without the validation."""
    cells = []
    for kernel in kernels(t):
        r, full = t.ratio(kernel, "unvalidated", "handwritten"), _ratio(t, kernel, "handwritten")
        if r is not None and full is not None:
            cells.append(f"`{kernel}` {full.median:.2f} → {r.median:.2f}")
    if not cells:
        return ""
    return ("- emitted ÷ hand-written, with → without the contract's validation (the emitted "
            "file with its parameter rules and finiteness checks of parameters, inputs and "
            "outputs removed, timed beside the others; its model checks stay): "
            + ", ".join(cells))


SMOKE_NOTE = ("Smoke run (`deltagen bench --quick`): it checks that every contender builds, "
              "runs and agrees with the emitted kernels; its few states and repetitions at "
              "its flags say nothing about speed, so no target is judged. Run `make bench` "
              "for the numbers.")


def targets_section(t: CTimings | None, later: dict[str, str], judged: bool = True
                    ) -> list[str]:
    """The speed targets and where this run stands, first in the report; a smoke run
    (``judged`` False) says so instead."""
    if not judged:
        return ["## Speed targets", "", SMOKE_NOTE, ""]
    lines = ["## Speed targets in this run", ""]
    if t is not None:
        met = []
        for kernel in kernels(t):
            verdict = _verdict(t, kernel, latency=False)
            ratio = _ratio(t, kernel, "handwritten")
            if kernel in TARGETS:
                lines.append(f"- `{kernel}` ≤ {TARGETS[kernel]}× hand-written: "
                             f"{ratio.median:.2f}× — {verdict.split(' ', 2)[-1]}"
                             f"{_without_validation(t, kernel)}")
            elif "not met" not in verdict:
                met.append(kernel)
        others = [k for k in kernels(t) if k not in TARGETS]
        if others:
            lines.append(f"- every other kernel ≤ 1.0× hand-written: {len(met)} of "
                         f"{len(others)} met ({', '.join(f'`{k}`' for k in met) or 'none'})")
        line = unvalidated_line(t)
        if line:
            lines.append(line)
    lines += [f"- {name}: {value}" for name, value in later.items()]
    return lines + [""]
