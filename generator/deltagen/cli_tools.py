"""Commands ``deltagen workspace`` and ``deltagen report``."""

from __future__ import annotations

import argparse
from pathlib import Path

from . import figures, report, workspace
from .params import load_preset, load_robot
from .runtime import generated_model


def _robot(args: argparse.Namespace):
    if args.robot:
        return load_robot(args.robot), Path(args.robot).stem
    return load_preset(args.preset), args.preset


def cmd_workspace(args: argparse.Namespace) -> int:
    robot, name = _robot(args)
    mod = generated_model("delta_model")
    wmap = workspace.workspace_map(mod, robot, workspace.WorkspaceGrid(args.grid, args.grid))
    for key, value in wmap.summary().items():
        print(f"{key:<22} {value:.4g}")
    z = workspace.best_height(wmap) if args.z is None else args.z
    out = Path(args.out)
    cut = workspace.horizontal_slice(mod, robot, z)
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
            sp_.add_argument("--grid", type=int, default=41, help="grid points per axis")
