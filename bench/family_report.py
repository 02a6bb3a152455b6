"""The report of a family benchmark run (bench/families.py): Markdown and JSON.

Every ratio is per repetition (the contenders ran chunk by chunk side by side in
one harness run), given as its median and interquartile range.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

from . import build, ctiming, families, machine, report

AT_SPEED = ("MuJoCo's qacc is not compared at the states' speeds: its equality constraints "
            "carry no velocity-product (J-dot q-dot) term.")


def _cell(s: ctiming.Spread | None, digits: int = 1) -> str:
    return s.fmt(digits) if s is not None else "—"


def kernel_rows(c: ctiming.CTimings) -> list[str]:
    rows = []
    for k in c.kernels():
        err = c.agreement.get((k, "sympy"), (float("nan"), 0, 0))[0]
        rows.append(f"| `{k}` | {_cell(c.spread(k, 'emitted'))} | {_cell(c.spread(k, 'sympy'))} | "
                    f"{_cell(c.ratio(k, 'emitted', 'sympy'), 2)} | {err:.1e} | "
                    f"{_cell(c.spread(k, 'mj_forward'), 0)} | "
                    f"{_cell(c.ratio(k, 'mj_forward', 'emitted'), 1)} |")
    return rows


def section(ft: families.FamilyTimings) -> list[str]:
    """The family's section: robot, method, one table row per kernel."""
    fam = families.FAMILIES[ft.family]
    c = ft.c
    mj = (f"mj_forward against the emitted forward dynamics; {ft.mujoco_note}. Checked before "
          f"timing at rest: max |qacc − q-ddot| / max |q-ddot| = {ft.mujoco_rest:.1e} "
          f"(limit {families.REST_AGREEMENT:.0e}). {AT_SPEED}"
          if ft.mujoco_rest is not None else "MuJoCo not run.")
    return [f"## {fam.title[0].upper()}{fam.title[1:]} (`{fam.module}`)", "",
            f"Robot: {ft.robot_name}, p = {tuple(round(v, 6) for v in ft.p)}. {c.states} states "
            f"x {c.reps} repetitions, flags `{ft.flags}`.", "",
            "Contenders: the emitted C; SymPy's C99 printer with `sympy.cse` on the same kernel "
            "programs (the emitted file's validation helpers, so only the printer differs), "
            f"checked before timing to agree within {ctiming.AGREEMENT['sympy']:.0e} of each "
            f"kernel's largest output with the same status on every state; {mj}", "",
            "| kernel | emitted ns | SymPy C ns | emitted ÷ SymPy C | SymPy max rel. diff | "
            "mj_forward ns | mj_forward ÷ emitted |", "|---|---|---|---|---|---|---|",
            *kernel_rows(c), "",
            "ns per call: median [interquartile range] over the repetitions; ratios per "
            "repetition.", ""]


def render(results: list[families.FamilyTimings], machine_rows) -> str:
    lines = ["# deltagen benchmark: the linear and four-axis families", "",
             "Written by `deltagen bench --family` (bench/families.py). Numbers from one run "
             "on a shared machine: read the ratios, not the absolute times.", "",
             *report.machine_lines(machine_rows), ""]
    for ft in results:
        lines += section(ft)
    return "\n".join(lines).rstrip() + "\n"


def summary(results: list[families.FamilyTimings], machine_rows) -> dict:
    out = {"machine": dict(machine_rows), "families": {}}
    for ft in results:
        c, kernels = ft.c, {}
        for k in c.kernels():
            entry = {}
            for contender in ("emitted", "sympy", "mj_forward"):
                s = c.spread(k, contender)
                if s is not None:
                    entry[contender] = {"ns": s.median, "q1": s.q1, "q3": s.q3}
                if s is not None and contender != "emitted":
                    r = c.ratio(k, contender, "emitted")
                    entry[contender]["over_emitted"] = vars(r)
            kernels[k] = entry
        out["families"][ft.family] = {"robot": ft.robot_name, "flags": ft.flags,
                                      "states": c.states, "reps": c.reps,
                                      "mujoco_rest_agreement": ft.mujoco_rest,
                                      "kernels": kernels}
    return out


def main(names: tuple[str, ...], out: Path, *, preset: str | None = None, states: int = 4000,
         reps: int = 21, opt: str = build.OPT, kernels: tuple[str, ...] = (),
         mujoco: bool = True) -> list[families.FamilyTimings]:
    """Run every family of ``names`` in turn; write ``out`` and its JSON beside it."""
    rows = machine.description()
    results = []
    with tempfile.TemporaryDirectory(prefix="deltagen-bench-family-") as tmp:
        for name in names:
            print(f"[bench {time.strftime('%H:%M:%S')}] {name}: {states} states x {reps} "
                  "repetitions", file=sys.stderr, flush=True)
            results.append(families.run(name, Path(tmp) / name, preset=preset, states=states,
                                        reps=reps, opt=opt, names=kernels, mujoco=mujoco))
            out.write_text(render(results, rows), encoding="utf-8")
            out.with_suffix(".json").write_text(json.dumps(summary(results, rows), indent=1)
                                                + "\n", encoding="utf-8")
    return results
