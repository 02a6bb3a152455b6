"""Command ``deltagen import-klipper``: a Klipper delta printer's configuration as a
linear Delta robot file."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import checks as cli_checks
from ..description.klipper import TOWERS
from ..description.klipper_file import ASSUMED_MASSES, MASS_UNITS, import_klipper, parse_masses

HELP = "write a linear Delta robot file from a Klipper delta printer configuration"
DESCRIPTION = (
    f"{HELP}. Reads [printer] (kinematics: delta, delta_radius, print_radius) and "
    "[stepper_a/b/c] (arm_length, angle, position_endstop) with Klipper's defaults, "
    "following [include] and taking the SAVE_CONFIG block over the rest. Chain 1 is "
    "tower A; the model's +x points at it. Klipper has no masses: those not given with "
    "--masses are ASSUMED placeholders, marked so in the file. Writes CONFIG_STEM.toml.")


def cmd_import_klipper(args: argparse.Namespace) -> int:
    source = Path(args.config)
    out = cli_checks.out_file("--out", args.out, f"{source.stem}.toml", (".toml",))
    masses, given = parse_masses(args.masses)
    result = import_klipper(source, args.name, args.symmetrize, masses, given)
    if args.symmetrize and result.tmap.exact:
        raise ValueError(f"--symmetrize: the towers of {source} are 120 deg apart with equal "
                         "arms already; it would change nothing")
    out.write_text(result.text, encoding="utf-8")
    tmap, delta = result.tmap, result.delta
    towers = ", ".join(f"chain {i + 1} = tower {TOWERS[k].upper()}"
                       for i, k in enumerate(tmap.chains))
    print(f"wrote {out}")
    print(f"  {towers}; the model's +x axis at {tmap.rotation_deg:.6g} deg in Klipper's frame")
    print(f"  r_a - r_b = delta_radius {tmap.delta_radius:.6g} mm, l_b = arm_length "
          f"{tmap.arm_length:.6g} mm; q_i = stepper position / 1000 (m)")
    if not tmap.exact:
        print(f"  APPROXIMATION (--symmetrize): the toolhead moves by up to "
              f"{tmap.worst_position_error_mm:.3g} mm, the carriage heights by up to "
              f"{tmap.worst_height_error_mm:.3g} mm over the print area (radius "
              f"{delta.build_radius():.6g} mm)")
    if result.assumed:
        values = ", ".join(f"{n} = {getattr(ASSUMED_MASSES, n):g} {MASS_UNITS[n]}"
                           for n in result.assumed)
        print(f"deltagen: warning: Klipper's configuration has no masses: {values} are "
              f"ASSUMED placeholders; weigh the parts and edit {out} (or give --masses)",
              file=sys.stderr)
    return 0


def add_command(sub) -> None:
    sp_ = sub.add_parser("import-klipper", help=HELP, description=DESCRIPTION,
                         epilog=cli_checks.OUTPUT_RULE)
    sp_.set_defaults(func=cmd_import_klipper)
    sp_.add_argument("config", help="the Klipper configuration (printer.cfg)")
    sp_.add_argument("--out", help="a .toml file or an existing directory (default "
                     f"./{cli_checks.DEFAULT_OUT}/CONFIG_STEM.toml)")
    sp_.add_argument("--name", help="the robot's name in the file (default: from the file name)")
    sp_.add_argument("--symmetrize", action="store_true",
                     help="accept towers not 120 deg apart or unequal arms (as DELTA_CALIBRATE "
                     "leaves them) by the nearest symmetric towers and the mean arm; the "
                     "carriage-height error this makes is printed and written into the file")
    sp_.add_argument("--masses", help="known values, e.g. 'm_plate=0.21,m_carriage=0.12' "
                     f"(fields {', '.join(MASS_UNITS)}; SI units); the others are ASSUMED")
