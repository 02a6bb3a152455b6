"""Command ``deltagen figure``: the figures of docs/figures (PNG; GIF for the animation).

``mass-matrix`` draws a cut of M over the workspace, ``tracking`` and
``robustness`` run the closed loops of ``deltagen simulate`` (with its options,
``cli.control``) and draw them, ``animation`` animates the pick-and-place cycle.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from . import checks as checks
from . import control as cli_control
from ..control import feasibility
from ..control.controllers import KINDS
from ..control.experiments import format_table, mass_matrix_cut, thesis_sim
from ..control.robustness import compare, format_rows, sweep_cases
from ..control.task_space import simulate
from ..description.params import RobotParams
from ..extras import import_optional


def _animation_excess(robot: RobotParams, limits) -> list[str]:
    """The animated cycle (lumping's fast cycle, lumped model) against the limits."""
    if limits is None:
        return []
    from ..analysis.lumping import cycle
    from ..checking.runtime import generated_model

    lumped = generated_model("delta_model")
    ref, _ = cycle(lumped, robot)
    return feasibility.reference_excess(lumped, robot.as_tuple(), ref, limits)


#: Options each figure uses besides --robot, --preset and --out.
FIGURE_OPTIONS = {"mass-matrix": ("grid",),
                  "tracking": (*cli_control.TRACKING_OPTIONS, "rate", "param_error", "strict"),
                  "robustness": ("duration", "conveyor_speed", "rate", "strict"),
                  "animation": ("strict",)}


def cmd_figure(args: argparse.Namespace) -> int:
    figures = import_optional("deltagen.control.figures", "deltagen figure")

    own = ("robot", "preset", "out", "kind", *FIGURE_OPTIONS[args.kind])
    checks.unused(args, sorted(checks.given(args) - set(own), key=checks.flag),
                  f"not used by `figure {args.kind}`, which takes "
                  + ", ".join(checks.flag(d) for d in own if d != "kind"))
    cli_control.check_rate(args)
    robot = cli_control.robot_of(args)
    name = args.robot and Path(args.robot).stem or args.preset
    if args.kind == "animation":
        cycle_animation = import_optional("deltagen.analysis.animation",
                                          "deltagen figure animation").cycle_animation
        gif = checks.out_file("--out", args.out, f"pick_and_place_{name}.gif", (".gif",))
        excess = _animation_excess(robot, cli_control.limits_of(args))
        if args.strict and excess:
            return int(cli_control.report([e.replace("warning:", "refused (--strict):", 1)
                                    for e in excess]))
        print(f"wrote {cycle_animation(robot, name, gif)}")
        cli_control.report(excess)
        return 0
    if args.kind == "tracking":
        cli_control.check_tracking(args)
    elif args.kind == "robustness":
        cli_control.check_thesis(args, args.rate, gains=False)
    grid = checks.count("--grid", args.grid, *checks.MASS_MATRIX_GRID)
    out = checks.out_file("--out", args.out, f"{args.kind}_{name}.png", (".png",))
    excess: list[str] = []
    if args.kind == "mass-matrix":
        cut = mass_matrix_cut(robot, n=grid)
        out = figures.mass_matrix_figure(cut, name, out)
        print(f"diagonal max/min {cut.diag_ratio:.3f}, max |M_ij|/M_ii {cut.coupling_ratio:.3f}, "
              f"mean {cut.coupling_mean_ratio:.3f}")
    elif args.kind == "tracking":
        limits = cli_control.limits_of(args)
        if cli_control.refused(args, robot, limits):
            return 1
        res = cli_control.run_tracking_of(args, robot, KINDS)
        excess = feasibility.tracking_excess(res, limits) if limits else []
        out = figures.tracking_figure(res, f"{name}: plant {res.plant_model}, "
                                      f"{res.trajectory.cycle_time} s pick-and-place cycle", out)
        print(format_table(res.table))
    else:
        sim = thesis_sim(robot, duration=args.duration, speed=args.conveyor_speed,
                         dt=1.0 / args.rate)
        res = simulate(sim, sweep_cases(sim))
        limits = cli_control.limits_of(args)
        excess = feasibility.task_excess(res, limits) if limits else []
        rows = compare(res)
        out = figures.robustness_figure(res, rows, f"{name}: thesis chapter 3, conveyor target",
                                        out)
        print(format_rows(rows))
    print(f"wrote {out}")
    return 1 if cli_control.report(excess) and args.strict else 0


def add_command(sub) -> None:
    """Register ``figure``."""
    fp = sub.add_parser("figure", help="write a figure of the documentation (PNG; GIF for "
                        "animation)",
                        description="write a figure of the documentation (docs/control.md): "
                        "mass-matrix uses "
                        "--grid, tracking the options of Codourey's controllers, robustness "
                        "--duration, --conveyor-speed and --rate. " + cli_control.OPTION_RULE)
    fp.add_argument("kind", choices=cli_control.FIGURES)
    fp.epilog = cli_control.EXIT_CODES + ". " + checks.OUTPUT_RULE
    fp.add_argument("--out", help=f"PNG file (animation: GIF), or an existing directory to "
                    f"write KIND_ROBOT.png (animation: pick_and_place_ROBOT.gif) into "
                    f"(default ./{checks.DEFAULT_OUT}/)")
    lo, hi = checks.MASS_MATRIX_GRID
    fp.add_argument("--grid", type=int, default=26,
                    help=f"mass-matrix grid points per side, {lo} to {hi} (default 26)")
    cli_control.add_common_options(fp)
    fp.set_defaults(func=cmd_figure)
