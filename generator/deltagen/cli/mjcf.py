"""``deltagen export-mjcf``: the robot as an MJCF file (``peers.mjcf``)."""

from __future__ import annotations

from pathlib import Path

from ..description.linear_params import LinearRobotParams, load_any_robot, load_linear_preset
from ..description.params import load_preset, preset_names
from ..peers.mjcf import KINDS, export_mjcf, mjcf
from ..peers.mjcf_linear import export_linear_mjcf, linear_mjcf
from .checks import DEFAULT_PRESET

def xml_path(out: str | None, default_name: str) -> Path:
    """Where the file goes: ``default_name`` in the current directory without --out,
    inside --out when it is an existing directory, else --out itself, which must
    end in .xml and lie in an existing directory (none is created)."""
    if out is None:
        return Path(default_name)
    path = Path(out)
    if path.is_dir():
        return path / default_name
    if path.suffix.lower() != ".xml":
        raise ValueError(f"--out = {out!r}: must be a .xml file or an existing directory")
    if not path.parent.is_dir():
        raise ValueError(f"--out = {out!r}: directory {str(path.parent)!r} does not exist "
                         "(it is not created)")
    return path


def _robot(args):
    """The robot of --robot (either family) or --preset (a rotary or a linear preset)."""
    if args.robot:
        return load_any_robot(args.robot)
    if args.preset in preset_names("linear"):
        return load_linear_preset(args.preset)
    return load_preset(args.preset)


def _cmd_export(args) -> int:
    robot = _robot(args)
    name = Path(args.robot).stem if args.robot else args.preset
    out = xml_path(args.out, f"{name}_{args.model}.xml")
    if isinstance(robot, LinearRobotParams):
        linear_mjcf(robot, args.model)  # the flavour's own rules, before any work
        print(export_linear_mjcf(robot, args.model, out))
        return 0
    mjcf(robot, args.model)
    print(export_mjcf(robot, args.model, out))
    return 0


def add_command(sub) -> None:
    """``deltagen export-mjcf``: the robot as an MJCF file for MuJoCo."""
    help_ = "write the robot as an MJCF file (MuJoCo) that opens at rest at key 'home'"
    sp_ = sub.add_parser("export-mjcf", help=help_, description=help_)
    sp_.set_defaults(func=_cmd_export)
    sp_.add_argument("--robot", help="robot description (TOML), rotary or linear")
    sp_.add_argument("--preset", default=DEFAULT_PRESET,
                     help=f"robot preset name (default {DEFAULT_PRESET})")
    sp_.add_argument("--model", choices=KINDS, default="rod",
                     help="rod: forearms as uniform rods (delta_rod_model); lumped: "
                     "Codourey's massless forearms (delta_model); default rod. A linear "
                     "Delta (robot file or preset): the same two flavours, lumped being "
                     "the bodies of delta_linear_model")
    sp_.add_argument("--out", help="an .xml file, or an existing directory to write "
                     "NAME_MODEL.xml into (default: the current directory)")
