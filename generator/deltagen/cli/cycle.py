"""Command ``deltagen cycle``: the shortest pick-and-place cycle under the motor limits.

Along the fixed path (the rating cycle, 25 mm up, 305 mm across, 25 mm down and
back, corners rounded to 12.5 mm, or a user path) by TOPP-RA on the emitted
kernels, and over a free path (clearance 25 mm over the pick-place line) by an
optimal-control problem in CasADi and IPOPT.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from . import checks as cli_checks
from ..cycle.ocp import clearance_shortfall
from ..cycle.path import read_path_csv
from ..cycle.solve import CycleSetup, solve_cycle
from ..cycle.summary import active_spans, format_spans, plant_ratios, result_json
from ..description.limits import load_limits, violations
from ..description.params import load_robot, preset_path
from ..checking.runtime import available_models, check_model_name, generated_model

#: The plant a lumped-model plan is re-evaluated on, when it has been emitted.
ROD_PLANT = "delta_rod_model"

#: Re-evaluated trajectories may exceed a limit by this share (the grid's discretisation).
TOLERANCE = 0.01


def _robot_file(args) -> Path:
    return Path(args.robot) if args.robot else preset_path(args.preset)


def _setup(args) -> tuple[CycleSetup, str]:
    path = _robot_file(args)
    robot, limits = load_robot(path), load_limits(path)
    if args.payload is not None:
        if not (math.isfinite(args.payload) and 0.0 <= args.payload <= 1000.0):
            raise ValueError(f"--payload = {args.payload!r} kg: must be in [0, 1000]")
        robot = replace(robot, m_payload=args.payload)
    try:
        check_model_name(args.model)
    except (ValueError, FileNotFoundError) as exc:
        raise ValueError(f"--model = {args.model!r}: {exc}") from None
    points = _points(args.path)
    cli_checks.count("--grid", args.grid, 50, 20000)
    return CycleSetup(robot, limits, args.model, points, args.grid), args.robot or args.preset


def _figure_path(args, name: str) -> Path | None:
    """--figure: a .png in an existing folder, or an existing directory (never created)."""
    if args.figure is None:
        return None
    return cli_checks.out_file("--figure", args.figure, f"cycle_{Path(name).stem}.png", (".png",))


def _points(text: str | None):
    if text is None:
        return None
    try:
        return read_path_csv(text)
    except OSError as exc:
        raise ValueError(f"--path = {text!r}: cannot read: {exc.strerror}") from None


def _check_limits(res) -> list[str]:
    """Warnings for any trajectory over a limit by more than TOLERANCE, and for an
    IPOPT run that did not converge."""
    lim = res.setup.limits
    lines = [f"deltagen: warning: the free-path optimisation of leg {k + 1} ended with "
             f"{s.status} after {s.iterations} iterations: its trajectory is not an optimum"
             for k, s in enumerate(res.solutions) if s.status != "Solve_Succeeded"]
    short, d = clearance_shortfall(res.clearance, res.fixed.x)
    if short > 0.0:
        lines.append(f"deltagen: note: the fixed path comes {1e3 * short:.1f} mm below the "
                     f"{1e3 * res.clearance.height:.0f} mm clearance {1e3 * d:.1f} mm along the "
                     "pick-place line, where the free path must keep it: the free path can "
                     "be the slower one")
    for label, tr in (("fixed-path", res.fixed), ("free-path", res.free)):
        if tr is None:
            continue
        for e in violations(lim, tr.t, tr.qd, tr.tau, TOLERANCE):
            lines.append(f"deltagen: warning: the {label} trajectory: {e.sentence()}")
    return lines


def _print_human(res, name: str, path_file: str | None) -> None:
    s, lim = res.setup, res.setup.limits
    print(f"robot: {name}, payload {s.robot.m_payload:g} kg, model {s.model}")
    print(f"limits: tau_max {', '.join(f'{v:g}' for v in lim.tau_max)} N m, qd_max "
          f"{', '.join(f'{v:g}' for v in lim.qd_max)} rad/s ({lim.source})")
    if s.points is None:
        c = res.clearance
        print(f"path: rating cycle {1e3 * c.height:.1f} / {1e3 * np.linalg.norm(c.place - c.pick):.1f}"
              f" / {1e3 * c.height:.1f} mm (scale {res.scale:.3f}), corners r = "
              f"{1e3 * c.corner:.2f} mm, pick {np.round(1e3 * c.pick, 1).tolist()} mm")
    else:
        print(f"path: {len(s.points)} plate points from {path_file} (cubic spline), "
              "there and back")
    legs = [p.time for p in res.profiles]
    print(f"\n{'':<12}{'cycle (s)':>10}{'cycles/min':>12}{'pick->place':>13}{'place->pick':>13}")
    print(f"{'fixed path':<12}{res.fixed.time:>10.4f}{60 / res.fixed.time:>12.1f}"
          f"{legs[0]:>13.4f}{legs[1]:>13.4f}")
    if res.free is not None:
        fl = [x.time for x in res.solutions]
        gain = 100 * (1 - res.free.time / res.fixed.time)
        word = "faster" if gain >= 0 else "slower"
        print(f"{'free path':<12}{res.free.time:>10.4f}{60 / res.free.time:>12.1f}"
              f"{fl[0]:>13.4f}{fl[1]:>13.4f}   ({abs(gain):.1f} % {word})")
        print("IPOPT: " + ", ".join(f"{x.status} in {x.iterations} iterations"
                                    for x in res.solutions))
    print("\nactive limits (|value| >= 99 % of the limit):")
    print("  fixed path:")
    print("\n".join(format_spans(active_spans(res.fixed, lim), legs[0])))
    if res.free is not None:
        print("  free path:")
        print("\n".join(format_spans(active_spans(res.free, lim), res.solutions[0].time)))
    if res.plant_check:
        r = res.plant_check["peak_tau_ratio"]
        print(f"\non the plant {res.plant_check['plant']}: peak |tau| / tau_max " + ", ".join(
            f"{k.replace('_', ' ')} {v:.4f}" for k, v in r.items())
            + " (above 1: plan with tau_max / that ratio; see bench/cycle_rod.py)")
    print("\ntimes: " + ", ".join(f"{k} {v:.2f}" for k, v in res.timings.items()))


def cmd_cycle(args: argparse.Namespace) -> int:
    setup, name = _setup(args)
    figure = _figure_path(args, name)
    res = solve_cycle(setup, time.perf_counter)
    if setup.model != ROD_PLANT and ROD_PLANT in available_models():
        res.plant_check = {"plant": ROD_PLANT,
                           "peak_tau_ratio": plant_ratios(res, generated_model(ROD_PLANT))}
    for line in _check_limits(res):
        print(line, file=sys.stderr)
    if args.json:
        print(json.dumps(result_json(res, name)))
    else:
        _print_human(res, name, args.path)
    if figure is not None:
        from ..cycle.figures import cycle_figure

        cycle_figure(res, name, figure)
        print(f"wrote {figure}", file=sys.stderr if args.json else sys.stdout)
    return 0


def add_command(sub) -> None:
    """Register ``cycle``."""
    sp = sub.add_parser("cycle", help="shortest pick-and-place cycle under the motor limits",
                        description=__doc__.splitlines()[0])
    sp.add_argument("--robot", help="robot description (TOML) with a [limits] table")
    sp.add_argument("--preset", default="autonox_rl5", help="robot preset (default autonox_rl5)")
    sp.add_argument("--payload", type=float, default=None,
                    help="payload (kg), replaces the robot file's m_payload")
    sp.add_argument("--path", help="CSV of plate points x,y,z (m), pick first, place last; "
                    "the cycle runs there and back (default: the rating cycle)")
    sp.add_argument("--model", default="delta_model",
                    help="emitted model module (default delta_model)")
    sp.add_argument("--grid", type=int, default=1000, help="TOPP grid segments per leg, 1000")
    sp.add_argument("--json", action="store_true", help="one JSON object on stdout")
    sp.add_argument("--figure", help="PNG path, or an existing directory for cycle_ROBOT.png")
    sp.epilog = ("exit codes: 0 success (an excess of the limits beyond 1 % after "
                 "re-evaluation is a warning on stderr); 2 a bad option, robot file or path, "
                 "missing [limits], or limits that no motion along the path can hold")
    sp.set_defaults(func=cmd_cycle)
