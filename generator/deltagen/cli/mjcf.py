"""``deltagen export-mjcf``: the robot as an MJCF file (``peers.mjcf``)."""

from __future__ import annotations

from pathlib import Path

from ..description.params import load_preset, load_robot
from ..peers.mjcf import KINDS, export_mjcf, mjcf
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


def _cmd_export(args) -> int:
    robot = load_robot(args.robot) if args.robot else load_preset(args.preset)
    name = Path(args.robot).stem if args.robot else args.preset
    out = xml_path(args.out, f"{name}_{args.model}.xml")
    mjcf(robot, args.model)  # the flavour's own rules, before any work
    print(export_mjcf(robot, args.model, out))
    return 0


def add_command(sub) -> None:
    """``deltagen export-mjcf``: the robot as an MJCF file for MuJoCo."""
    help_ = "write the robot as an MJCF file (MuJoCo) that opens at rest at key 'home'"
    sp_ = sub.add_parser("export-mjcf", help=help_, description=help_)
    sp_.set_defaults(func=_cmd_export)
    sp_.add_argument("--robot", help="robot description (TOML)")
    sp_.add_argument("--preset", default=DEFAULT_PRESET,
                     help=f"robot preset name (default {DEFAULT_PRESET})")
    sp_.add_argument("--model", choices=KINDS, default="rod",
                     help="rod: forearms as uniform rods (delta_rod_model); lumped: "
                     "Codourey's massless forearms (delta_model); default rod")
    sp_.add_argument("--out", help="an .xml file, or an existing directory to write "
                     "NAME_MODEL.xml into (default: the current directory)")
