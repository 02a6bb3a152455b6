"""Commands ``deltagen workspace``, ``deltagen report`` and ``deltagen export-casadi``."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from . import checks as cli_checks
from ..analysis import workspace
from ..extras import import_optional
from ..description.params import load_preset, load_robot
from ..checking.runtime import generated_model


def _robot(args: argparse.Namespace):
    if args.robot:
        return load_robot(args.robot), Path(args.robot).stem
    return load_preset(args.preset), args.preset


def cmd_workspace(args: argparse.Namespace) -> int:
    figures = import_optional("deltagen.analysis.figures", "deltagen workspace (its figures)")
    if args.z is not None and not math.isfinite(args.z):
        raise ValueError(f"--z = {args.z!r} m: must be finite")
    n = cli_checks.count("--grid", args.grid, *cli_checks.WORKSPACE_GRID)
    robot, name = _robot(args)
    out = cli_checks.out_dir("--out", args.out, "two figures")
    mod = generated_model("delta_model")
    wmap = workspace.workspace_map(mod, robot, workspace.WorkspaceGrid(n, n))
    if not wmap.reachable.any():
        raise ValueError(f"no reachable plate position on the {n}^3 grid: try a finer --grid")
    z = workspace.best_height(wmap) if args.z is None else args.z
    cut = workspace.horizontal_slice(mod, robot, z)
    if not cut.reachable.any():
        summary = wmap.summary()
        raise ValueError(f"--z = {z!r} m: the cut holds no reachable plate position "
                         f"(reachable heights on the grid: {summary['z_min_m']:.4g} to "
                         f"{summary['z_max_m']:.4g} m)")
    for key, value in wmap.summary().items():
        print(f"{key:<22} {value:.4g}")
    print(figures.workspace_slice_figure(cut, name, out / f"{name}_workspace_slice.png"))
    print(figures.workspace_3d_figure(wmap, name, out / f"{name}_workspace_3d.png"))
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    report = import_optional("deltagen.analysis.report", "deltagen report")
    robot, name = _robot(args)
    md = cli_checks.out_file("--out", args.out, f"{name}.md", (".md",))
    print(report.write_report(robot, name, md.parent, md.stem))
    return 0


HELP = {"workspace": ("reachable workspace: summary and figures",
                      "the two figures ROBOT_workspace_slice.png and ROBOT_workspace_3d.png, "
                      "into --out, an existing directory"),
        "report": ("a Markdown model report with equations, checks and figures",
                   "ROBOT.md and its figures ROBOT_*.png; --out is the .md file (figures "
                   "beside it, named after it) or an existing directory")}


def cmd_export_casadi(args: argparse.Namespace) -> int:
    registry = import_optional("deltagen.lowering.models", "deltagen export-casadi")

    models = cli_checks.model_names("--models", args.models, registry.MODELS)
    out = cli_checks.out_dir("--out", args.out, "one .casadi file per kernel")
    paths = registry.export_casadi(models, out)
    print(f"wrote {len(paths)} CasADi Functions to {out} "
          "(load each with casadi.Function.load; inputs (p, state...); outputs (result, "
          "row-major; checks: the state is valid where every entry is >= 0))")
    return 0


def _add_export_casadi(sub) -> None:
    help_ = "save the CasADi Function of every kernel (for optimal-control tools)"
    sp_ = sub.add_parser("export-casadi", help=help_, epilog=cli_checks.OUTPUT_RULE,
                         description=f"{help_}: one PREFIX_KERNEL.casadi per kernel")
    sp_.set_defaults(func=cmd_export_casadi)
    sp_.add_argument("--models", default="lumped,rod", help="comma-separated models")
    sp_.add_argument("--out", help=f"an existing directory (default ./{cli_checks.DEFAULT_OUT}/)")


def add_command(sub) -> None:
    from .checks import DEFAULT_PRESET

    for name, fn in (("workspace", cmd_workspace), ("report", cmd_report)):
        help_, writes = HELP[name]
        sp_ = sub.add_parser(name, help=help_, description=f"{help_}. Writes {writes}.",
                             epilog=cli_checks.OUTPUT_RULE)
        sp_.set_defaults(func=fn)
        sp_.add_argument("--robot", help="robot description (TOML); not with --preset")
        sp_.add_argument("--preset", default=DEFAULT_PRESET, help="robot preset name")
        sp_.add_argument("--out", help=f"where to write (default ./{cli_checks.DEFAULT_OUT}/)")
        if name == "workspace":
            sp_.add_argument("--z", type=float, help="height of the cut (m); default: widest")
            lo, hi = cli_checks.WORKSPACE_GRID
            sp_.add_argument("--grid", type=int, default=41,
                             help=f"grid points per axis, {lo} to {hi} (default 41)")
    _add_export_casadi(sub)
