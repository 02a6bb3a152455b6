"""Commands ``deltagen workspace``, ``deltagen report`` and ``deltagen export-casadi``."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from . import checks as cli_checks
from ..analysis import workspace
from ..extras import import_optional
from ..description.linear_params import load_any_robot
from ..description.params import PRESETS_DIR, load_preset, load_robot, preset_family, preset_path
from ..checking.runtime import generated_model


def _robot(args: argparse.Namespace):
    if args.robot:
        return load_robot(args.robot), Path(args.robot).stem
    return load_preset(args.preset), args.preset


def _any_robot(args: argparse.Namespace):
    """(params of the robot's family, name): --robot FILE or --preset NAME of any family."""
    if args.robot:
        return load_any_robot(args.robot), Path(args.robot).stem
    other = PRESETS_DIR / f"{args.preset}.toml"
    family = preset_family(other) if other.is_file() else "rotary"
    return load_any_robot(preset_path(args.preset, family)), args.preset


def _rails(text: str | None, family: str) -> workspace.RailTravel | None:
    """--rails Q_MIN,Q_MAX (m) for a linear Delta; an error naming the value otherwise."""
    if family != "linear":
        if text is not None:
            raise ValueError(f"--rails = {text!r}: the rails' travel is for linear Deltas "
                             f"only; this robot is a {family} Delta")
        return None
    if text is None:
        raise ValueError("--rails Q_MIN,Q_MAX is required for a linear Delta: the carriages' "
                         "travel on the rails (m, heights of the carriage joints as q) bounds "
                         "its workspace, and the robot file does not hold it")
    parts = text.split(",")
    try:
        values = [float(v) for v in parts]
    except ValueError:
        values = []
    if len(values) != 2:
        raise ValueError(f"--rails = {text!r}: must be two numbers Q_MIN,Q_MAX (m)")
    try:
        return workspace.RailTravel(*values)
    except ValueError as exc:
        raise ValueError(f"--rails = {text!r}: {exc}") from None


FAMILY_NOTE = {"four_axis": "four-axis Delta: the workspace of the plate position X; psi = q4 "
                            "is free at every X (the fourth axis is decoupled), so psi plays "
                            "no part",
               "linear": "linear Delta: carriages above the plate, within --rails"}


def cmd_workspace(args: argparse.Namespace) -> int:
    figures = import_optional("deltagen.analysis.figures", "deltagen workspace (its figures)")
    if args.z is not None and not math.isfinite(args.z):
        raise ValueError(f"--z = {args.z!r} m: must be finite")
    n = cli_checks.count("--grid", args.grid, *cli_checks.WORKSPACE_GRID)
    robot, name = _any_robot(args)
    family = workspace.family_of_params(robot)
    rails = _rails(args.rails, family)
    out = cli_checks.out_dir("--out", args.out, "two figures")
    mod = generated_model(workspace.FAMILY_MODELS[family])
    wmap = workspace.workspace_map(mod, robot, workspace.WorkspaceGrid(n, n), rails)
    if not wmap.reachable.any():
        raise ValueError(f"no reachable plate position on the {n}^3 grid: try a finer --grid")
    z = workspace.best_height(wmap) if args.z is None else args.z
    cut = workspace.horizontal_slice(mod, robot, z, rails=rails)
    if not cut.reachable.any():
        summary = wmap.summary()
        raise ValueError(f"--z = {z!r} m: the cut holds no reachable plate position "
                         f"(reachable heights on the grid: {summary['z_min_m']:.4g} to "
                         f"{summary['z_max_m']:.4g} m)")
    if family in FAMILY_NOTE:
        print(FAMILY_NOTE[family])
    for key, value in wmap.summary().items():
        print(f"{key:<22} {value:.4g}")
    print(figures.workspace_slice_figure(cut, name, out / f"{name}_workspace_slice.png"))
    print(figures.workspace_3d_figure(wmap, name, out / f"{name}_workspace_3d.png"))
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    robot, name = _any_robot(args)
    family = workspace.family_of_params(robot)
    rails = None if family == "linear" and args.rails is None else _rails(args.rails, family)
    if family != "rotary":
        fam_report = import_optional("deltagen.analysis.family_report", "deltagen report")
        md = cli_checks.out_file("--out", args.out, f"{name}.md", (".md",))
        print(fam_report.write_family_report(robot, name, md.parent, md.stem, rails))
        return 0
    report = import_optional("deltagen.analysis.report", "deltagen report")
    robot, name = _robot(args)
    md = cli_checks.out_file("--out", args.out, f"{name}.md", (".md",))
    print(report.write_report(robot, name, md.parent, md.stem))
    return 0


HELP = {"workspace": ("reachable workspace of a rotary, linear or four-axis Delta: summary "
                      "and figures",
                      "the two figures ROBOT_workspace_slice.png and ROBOT_workspace_3d.png, "
                      "into --out, an existing directory. The family is the robot file's "
                      "(or preset's): a linear Delta needs --rails; a four-axis Delta's "
                      "workspace is that of the plate position X (psi = q4 is free at every "
                      "X)"),
        "report": ("a Markdown model report with equations, checks and figures",
                   "ROBOT.md and its figures ROBOT_*.png (the family read from the robot file "
                   "or preset; a linear Delta's workspace figures need --rails); "
                   "--out is the .md file (figures beside it, named after it) or an existing "
                   "directory")}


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
        sp_.add_argument("--preset", default=DEFAULT_PRESET,
                         help="robot preset name (any family)")
        sp_.add_argument("--out", help=f"where to write (default ./{cli_checks.DEFAULT_OUT}/)")
        if name == "workspace":
            sp_.add_argument("--z", type=float, help="height of the cut (m); default: widest")
            lo, hi = cli_checks.WORKSPACE_GRID
            sp_.add_argument("--grid", type=int, default=41,
                             help=f"grid points per axis, {lo} to {hi} (default 41)")
            sp_.add_argument("--rails", metavar="Q_MIN,Q_MAX",
                             help="linear Deltas only (required there): the carriages' travel "
                                  "on the rails, m, as the heights q of the model")
        else:
            sp_.add_argument("--rails", metavar="Q_MIN,Q_MAX",
                             help="linear Deltas only: the carriages' travel on the rails (m, "
                                  "the heights q), for the workspace figures of the page")
    _add_export_casadi(sub)
