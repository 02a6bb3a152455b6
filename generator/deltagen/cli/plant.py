"""The plant options of ``deltagen simulate`` and ``deltagen figure tracking``:
joint friction, gearbox compliance, computation delay and the RK4 substeps
(docs/control.md).  Every option's default gives the plant without these
effects."""

from __future__ import annotations

import argparse
from dataclasses import fields, replace
from pathlib import Path

import numpy as np

from . import checks
from ..control.controllers import KINDS
from ..control.experiments import identify_friction
from ..control.friction import FrictionConfig
from ..control.plant import PlantConfig
from ..description.limits import GearboxCompliance, load_gearbox
from ..description.params import RobotDescriptionError, preset_path

#: Destinations of the options added here (for the applicability rule).
PLANT_OPTIONS = ("friction", "gearbox", "gear_stiffness", "gear_damping", "encoder", "delay",
                 "substeps", "friction_comp", "plain", "gear_comp")
FRICTION_FIELDS = tuple(f.name for f in fields(FrictionConfig))


def add_plant_options(g: argparse._ArgumentGroup) -> None:
    """Register the options on the group ``g``."""
    g.add_argument("--friction", default="",
                   help="joint friction of the plant, e.g. viscous=2,coulomb=4 (fields "
                   f"{', '.join(FRICTION_FIELDS)}; N m s/rad, N m, N m, rad/s, rad/s; the "
                   "sign is smoothed by tanh(v / smoothing)); default none")
    g.add_argument("--gearbox", action="store_true",
                   help="two-mass drive: the robot file's [gearbox] stiffness and damping "
                   "between the motor side (i_motor) and the arm")
    g.add_argument("--gear-stiffness", type=float, default=None,
                   help="gearbox stiffness (N m/rad, every joint) instead of the file's; "
                   "with --gear-damping")
    g.add_argument("--gear-damping", type=float, default=None,
                   help="gearbox damping (N m s/rad, every joint); with --gear-stiffness")
    g.add_argument("--encoder", choices=("motor", "link"), default=None,
                   help="what the encoder reads with a gearbox (default motor)")
    g.add_argument("--delay", type=int, default=0,
                   help="control periods between a command and its application (>= 0), 0")
    g.add_argument("--friction-comp", default="",
                   help="friction the feedforward laws (not pd) compensate: coefficients as "
                   "for --friction, or 'identify' (fit f_v, f_c by least squares on a run of "
                   "ff-dyn-shift first, and print the fit)")
    g.add_argument("--gear-comp", action="store_true",
                   help="the feedforward laws (not pd) advance their motor reference by the "
                   "gearbox deflection of their torque (needs --gearbox or --gear-stiffness)")
    g.add_argument("--plain", action="append", default=None, choices=KINDS,
                   help="repeatable: run this controller without the mass-matrix decoupling "
                   "(Codourey's plain PD: --plain pd)")
    g.add_argument("--substeps", type=int, default=2,
                   help="RK4 steps per control period (>= 1), 2; friction and stiff gears "
                   "may need more")


def friction_of(spec: str, option: str = "--friction") -> FrictionConfig:
    """FrictionConfig of ``--friction`` 'viscous=2,coulomb=4' (each field once)."""
    if not spec:
        return FrictionConfig()
    values: dict[str, float] = {}
    for item in spec.split(","):
        name, _, number = (t.strip() for t in item.partition("="))
        if name not in FRICTION_FIELDS:
            raise ValueError(f"{option} = {spec!r}: unknown field {name!r}; fields are "
                             f"{', '.join(FRICTION_FIELDS)}")
        if name in values:
            raise ValueError(f"{option} = {spec!r}: {name} given twice")
        try:
            values[name] = float(number)
        except ValueError:
            raise ValueError(f"{option} = {spec!r}: {name} = {number!r} is not a "
                             "number") from None
    try:
        return FrictionConfig(**values)
    except ValueError as exc:
        raise ValueError(f"{option} = {spec!r}: {exc}") from None


def gearbox_of(args) -> GearboxCompliance | None:
    """The compliance of --gearbox (robot file) or --gear-stiffness/--gear-damping."""
    explicit = (args.gear_stiffness, args.gear_damping)
    if explicit != (None, None):
        if None in explicit:
            raise ValueError("--gear-stiffness and --gear-damping go together: give both")
        checks.positive("--gear-stiffness", args.gear_stiffness, "N m/rad")
        checks.at_least("--gear-damping", args.gear_damping, 0.0, "N m s/rad")
        return GearboxCompliance((args.gear_stiffness,) * 3, (args.gear_damping,) * 3,
                                 "--gear-stiffness, --gear-damping")
    if not args.gearbox:
        if args.encoder is not None:
            raise ValueError(f"--encoder = {args.encoder!r}: only a gearbox (--gearbox or "
                             "--gear-stiffness) has a motor side apart from the link")
        return None
    path = Path(args.robot) if args.robot else preset_path(args.preset)
    try:
        return load_gearbox(path)
    except RobotDescriptionError as exc:
        raise ValueError(f"--gearbox: {exc}; or give --gear-stiffness and "
                         "--gear-damping") from None


def plant_config(args) -> PlantConfig:
    """The PlantConfig of every plant option (the base ones of cli_control too)."""
    checks.count("--delay", args.delay, 0)
    checks.count("--substeps", args.substeps, 1)
    try:
        return PlantConfig(dt=1.0 / args.rate, substeps=args.substeps,
                           motor_lag=args.motor_lag, tau_max=args.tau_max,
                           encoder_counts=args.encoder_counts, noise_std=args.noise,
                           seed=args.seed, friction=friction_of(args.friction),
                           gearbox=gearbox_of(args), encoder=args.encoder or "motor",
                           delay=args.delay)
    except ValueError as exc:
        if str(exc).startswith("--"):
            raise
        raise ValueError(f"plant options: {exc}") from None


def plain_of(args, kinds) -> tuple[str, ...]:
    """--plain, each among the controllers run."""
    if args.plain and args.no_decouple:
        raise ValueError("--plain: with --no-decouple every controller runs without the "
                         "decoupling already")
    for kind in args.plain or ():
        if kind not in kinds:
            raise ValueError(f"--plain = {kind!r}: not among the controllers run "
                             f"({', '.join(kinds)})")
    return tuple(args.plain or ())


def gear_comp_of(args, kinds) -> bool:
    """--gear-comp, checked: a gearbox and a feedforward law."""
    if not args.gear_comp:
        return False
    if not (args.gearbox or args.gear_stiffness is not None):
        raise ValueError("--gear-comp: the plant has no gearbox; add --gearbox or "
                         "--gear-stiffness")
    if not set(kinds) - {"pd"}:
        raise ValueError("--gear-comp: only the feedforward laws compensate the deflection, "
                         "and only pd is chosen")
    return True


def compensation_of(args, kinds) -> FrictionConfig | str:
    """--friction-comp: a FrictionConfig, or "identify"."""
    comp = ("identify" if args.friction_comp == "identify"
            else friction_of(args.friction_comp, "--friction-comp"))
    if args.friction_comp and not set(kinds) - {"pd"}:
        raise ValueError("--friction-comp: only the feedforward laws compensate friction, and "
                         "only pd is chosen")
    return comp


def with_compensation(setup, comp):
    """``setup`` with the friction compensation of ``compensation_of``; for
    "identify", the fit of ``identify_friction`` (printed) first."""
    if comp == "identify":
        fit = identify_friction(setup)
        print(f"friction identified on a run of ff-dyn-shift ({fit.samples} samples, "
              f"condition {fit.condition:.3g}, residual RMS {fit.residual_rms:.3g} N m): "
              f"f_v {fit.friction.viscous:.4g} +- {fit.std_error[-2]:.2g} N m s/rad, "
              f"f_c {fit.friction.coulomb:.4g} +- {fit.std_error[-1]:.2g} N m")
        comp = fit.friction
    return replace(setup, friction_compensation=comp)


def describe(cfg: PlantConfig) -> str:
    """One clause for the run's header line: the effects that are on."""
    parts = []
    f = cfg.friction
    if f.active:
        parts.append(f"friction f_v {f.viscous:g} N m s/rad, f_c {f.coulomb:g} N m"
                     + (f", f_s {f.stribeck:g} N m" if f.stribeck else ""))
    if cfg.gearbox is not None:
        parts.append(f"gearbox k {np.max(cfg.gearbox.stiffness):g} N m/rad, d "
                     f"{np.max(cfg.gearbox.damping):g} N m s/rad, encoder on the {cfg.encoder}")
    if cfg.delay:
        parts.append(f"delay {cfg.delay} tick" + ("s" if cfg.delay > 1 else ""))
    return "; plant: " + ", ".join(parts) if parts else ""


def describe_controllers(setup) -> str:
    """The clause of --plain and --friction-comp for the header line."""
    parts = []
    if setup.plain:
        parts.append(f"without decoupling: {', '.join(setup.plain)}")
    if setup.gear_compensation:
        parts.append("reference advanced by the gearbox deflection")
    f = setup.friction_compensation
    if f.active:
        parts.append(f"feedforward compensates f_v {f.viscous:.4g} N m s/rad, f_c "
                     f"{f.coulomb:.4g} N m")
    return "; " + ", ".join(parts) if parts else ""
