"""Commands ``deltagen simulate`` and ``deltagen figure`` (issue 4, control).

``simulate`` runs Codourey's controllers on the pick-and-place cycle and/or
the thesis's task-space laws on a conveyor target and prints the error
tables; ``figure`` writes the README's PNG figures.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

import numpy as np

from .control.controllers import KINDS, PDGains
from .control.experiments import (TrackingSetup, default_plant_model, format_table,
                                  mass_matrix_cut, run_tracking, thesis_sim)
from .control.plant import PlantConfig
from .control.robustness import compare, format_rows, sweep_cases
from .control.task_space import LAWS, Estimates, TaskCase, TaskGains, simulate
from .params import PARAM_NAMES, RobotParams, load_preset, load_robot

REPO_DIR = Path(__file__).resolve().parents[2]
FIGURES_DIR = REPO_DIR / "docs" / "figures"
FIGURES = ("mass-matrix", "tracking", "robustness")


def _triple(text: str, what: str) -> tuple[float, float, float]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3 or not np.all(np.isfinite(values)):
        raise ValueError(f"{what} = {text!r}: expected three comma-separated numbers")
    return values  # type: ignore[return-value]


def _scaled_robot(robot: RobotParams, spec: str) -> RobotParams:
    """The robot with fields scaled: spec 'l_a=1.08,l_b=0.95' (factors)."""
    if not spec:
        return robot
    changes = {}
    for item in spec.split(","):
        name, _, factor = item.partition("=")
        name = name.strip()
        if name not in PARAM_NAMES:
            raise ValueError(f"--param-error: unknown field {name!r}; fields are {', '.join(PARAM_NAMES)}")
        try:
            changes[name] = float(factor) * getattr(robot, name)
        except ValueError:
            raise ValueError(f"--param-error {name} = {factor!r}: not a number") from None
    return replace(robot, **changes)


def _robot(args) -> RobotParams:
    return load_robot(args.robot) if args.robot else load_preset(args.preset)


def _tracking_setup(args, robot: RobotParams, kinds) -> TrackingSetup:
    plant = PlantConfig(dt=1.0 / args.rate, motor_lag=args.motor_lag, tau_max=args.tau_max,
                        encoder_counts=args.encoder_counts, noise_std=args.noise, seed=args.seed)
    return TrackingSetup(robot, cycle_time=args.cycle_time, cycles=args.cycles,
                         payload_error=args.payload_error, gains=PDGains(args.omega, args.zeta),
                         decouple=not args.no_decouple, gravity=args.gravity, plant=plant,
                         plant_model=args.plant_model, kinds=tuple(kinds),
                         phase_shift=args.phase_shift)


def _print_tracking(args, robot: RobotParams, kinds) -> None:
    res = run_tracking(_tracking_setup(args, robot, kinds))
    pp = res.trajectory
    print(f"plant: {res.plant_model} (+{args.payload_error} kg payload unknown to the controller); "
          f"controller: delta_model; {1e3 * pp.width:.0f}/{1e3 * pp.height:.0f} mm cycle "
          f"at z = {1e3 * pp.centre[2]:.0f} mm, {pp.cycle_time} s x {args.cycles}, "
          f"{args.rate:.0f} Hz, T_m = {1e3 * args.motor_lag:.1f} ms, shift = "
          f"{1e3 * (args.motor_lag if args.phase_shift is None else args.phase_shift):.1f} ms, "
          f"omega = {args.omega} rad/s, "
          f"decoupled: {not args.no_decouple}, gravity in 1-2: {args.gravity}")
    print(format_table(res.table))
    print(f"peak |tau| per controller (N m): "
          + ", ".join(f"{k} {np.max(np.abs(res.tau[b])):.1f}" for b, k in enumerate(kinds)))


def _thesis_cases(args, sim, laws) -> list[TaskCase]:
    if args.sweep:
        return sweep_cases(sim, tuple(laws))
    est = Estimates(_triple(args.dc, "--dc"), _triple(args.offset, "--offset"),
                    _scaled_robot(sim.robot, args.param_error))
    gains = TaskGains(kp=(args.kp,) * 3, ki=(args.ki,) * 3)
    return [TaskCase(law, gains, est, args.dc) for law in laws]


def _print_thesis(args, robot: RobotParams, laws) -> None:
    sim = replace(thesis_sim(robot, duration=args.duration, speed=args.conveyor_speed),
                  dt=1.0 / args.rate)
    res = simulate(sim, _thesis_cases(args, sim, laws))
    v = sim.target.velocity
    print(f"velocity-controlled {args.preset if not args.robot else args.robot}, conveyor "
          f"{np.linalg.norm(v):.3f} m/s, {args.duration} s at {args.rate:.0f} Hz; errors in the "
          "thesis frame (beta0 = -30 deg), mean of the last 10 %")
    print(format_rows(compare(res)))


def _check_rate(args) -> None:
    if not (np.isfinite(args.rate) and args.rate > 0.0):
        raise ValueError(f"--rate = {args.rate!r} Hz: must be finite and > 0")


def cmd_simulate(args: argparse.Namespace) -> int:
    _check_rate(args)
    robot = _robot(args)
    chosen = args.controller or list(KINDS)
    kinds = [c for c in chosen if c in KINDS]
    laws = [c for c in chosen if c in LAWS]
    if kinds:
        _print_tracking(args, robot, kinds)
    if laws:
        _print_thesis(args, robot, laws)
    return 0


def cmd_figure(args: argparse.Namespace) -> int:
    from .control import figures

    _check_rate(args)
    robot = _robot(args)
    name = args.robot and Path(args.robot).stem or args.preset
    out = Path(args.out) if args.out else FIGURES_DIR / f"{args.kind}_{name}.png"
    if args.kind == "mass-matrix":
        cut = mass_matrix_cut(robot, n=args.grid)
        figures.mass_matrix_figure(cut, name, out)
        print(f"diagonal max/min {cut.diag_ratio:.3f}, max |M_ij|/M_ii {cut.coupling_ratio:.3f}, "
              f"mean {cut.coupling_mean_ratio:.3f}")
    elif args.kind == "tracking":
        res = run_tracking(_tracking_setup(args, robot, KINDS))
        figures.tracking_figure(res, f"{name}: plant {res.plant_model}, "
                                f"{res.trajectory.cycle_time} s pick-and-place cycle", out)
        print(format_table(res.table))
    else:
        sim = thesis_sim(robot, duration=args.duration, speed=args.conveyor_speed)
        res = simulate(sim, sweep_cases(sim))
        rows = compare(res)
        figures.robustness_figure(res, rows, f"{name}: thesis chapter 3, conveyor target", out)
        print(format_rows(rows))
    print(f"wrote {out}")
    return 0


def _common(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--robot", help="robot description (TOML)")
    sp.add_argument("--preset", default="autonox_rl5", help="robot preset (default autonox_rl5)")
    g = sp.add_argument_group("Codourey's controllers (pick-and-place cycle)")
    g.add_argument("--cycle-time", type=float, default=0.8, help="cycle time (s), default 0.8")
    g.add_argument("--cycles", type=int, default=2, help="cycles to run (default 2)")
    g.add_argument("--payload-error", type=float, default=0.5,
                   help="payload the controller does not know (kg), default 0.5")
    g.add_argument("--omega", type=float, default=40.0, help="PD bandwidth (rad/s), default 40")
    g.add_argument("--zeta", type=float, default=1.0, help="PD damping ratio, default 1")
    g.add_argument("--no-decouple", action="store_true", help="no mass-matrix decoupling")
    g.add_argument("--gravity", action="store_true", help="gravity feedforward in pd, ff-const")
    g.add_argument("--motor-lag", type=float, default=2e-3, help="current rise T_m (s), 0.002")
    g.add_argument("--phase-shift", type=float, default=None,
                   help="feedforward advance of ff-dyn-shift (s), default: --motor-lag")
    g.add_argument("--tau-max", type=float, default=np.inf, help="torque limit (N m), none")
    g.add_argument("--encoder-counts", type=int, default=2 ** 20, help="counts/rev, 2^20")
    g.add_argument("--noise", type=float, default=2e-6, help="position noise std (rad), 2e-6")
    g.add_argument("--seed", type=int, default=20261213, help="noise seed")
    g.add_argument("--plant-model", default="",
                   help=f"generated module of the plant (default now: {default_plant_model()})")
    g.add_argument("--rate", type=float, default=1000.0, help="controller rate (Hz), 1000")
    t = sp.add_argument_group("the thesis's task-space laws (conveyor target)")
    t.add_argument("--duration", type=float, default=2.4, help="run length (s), 2.4")
    t.add_argument("--conveyor-speed", type=float, default=None, help="m/s (default: fits the disc)")
    t.add_argument("--kp", type=float, default=10.0, help="K_p (1/s), 10")
    t.add_argument("--ki", type=float, default=25.0, help="K_i (1/s^2), 25")
    t.add_argument("--dc", default="1,1,1", help="diagonal of D_c, e.g. 1.2,0.8,1")
    t.add_argument("--offset", default="0,0,0", help="c_x (m) or c_s (px)")
    t.add_argument("--param-error", default="", help="estimate factors, e.g. l_a=1.08,l_b=0.95")
    t.add_argument("--sweep", action="store_true", help="run the README's robustness sweep")


def add_command(sub) -> None:
    """Register ``simulate`` and ``figure``."""
    sp = sub.add_parser("simulate", help="closed-loop simulation; prints the error table",
                        description=__doc__.splitlines()[0])
    sp.add_argument("--controller", action="append", choices=(*KINDS, *LAWS),
                    help="repeatable; default: the four controllers of Codourey's Fig. 6")
    _common(sp)
    sp.set_defaults(func=cmd_simulate)
    fp = sub.add_parser("figure", help="write a PNG figure of the README")
    fp.add_argument("kind", choices=FIGURES)
    fp.add_argument("--out", help="PNG path (default docs/figures/KIND_PRESET.png)")
    fp.add_argument("--grid", type=int, default=26, help="mass-matrix grid points per side")
    _common(fp)
    fp.set_defaults(func=cmd_figure)
