"""Commands ``deltagen workspace`` and ``deltagen report``."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from . import cli_checks, figures, report, workspace
from .params import load_preset, load_robot
from .runtime import generated_model


def _robot(args: argparse.Namespace):
    if args.robot:
        return load_robot(args.robot), Path(args.robot).stem
    return load_preset(args.preset), args.preset


def cmd_workspace(args: argparse.Namespace) -> int:
    if args.z is not None and not math.isfinite(args.z):
        raise ValueError(f"--z = {args.z!r} m: must be finite")
    n = cli_checks.count("--grid", args.grid, *cli_checks.WORKSPACE_GRID)
    robot, name = _robot(args)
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
    out = Path(args.out)
    print(figures.workspace_slice_figure(cut, name, out / f"{name}_workspace_slice.png"))
    print(figures.workspace_3d_figure(wmap, name, out / f"{name}_workspace_3d.png"))
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    robot, name = _robot(args)
    print(report.write_report(robot, name, Path(args.out)))
    return 0


def add_command(sub) -> None:
    from .cli import DEFAULT_PRESET

    for name, fn, help_ in (
            ("workspace", cmd_workspace, "reachable workspace: summary and figures"),
            ("report", cmd_report, "a Markdown model report with equations, checks and figures")):
        sp_ = sub.add_parser(name, help=help_, description=help_)
        sp_.set_defaults(func=fn)
        sp_.add_argument("--robot", help="robot description (TOML)")
        sp_.add_argument("--preset", default=DEFAULT_PRESET, help="robot preset name")
        sp_.add_argument("--out", default="docs/report" if name == "report" else "docs/figures",
                         help="output folder")
        if name == "workspace":
            sp_.add_argument("--z", type=float, help="height of the cut (m); default: widest")
            lo, hi = cli_checks.WORKSPACE_GRID
            sp_.add_argument("--grid", type=int, default=41,
                             help=f"grid points per axis, {lo} to {hi} (default 41)")
