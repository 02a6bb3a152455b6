"""Command ``deltagen simulate`` (control), and the options it shares with ``figure``.

``simulate`` runs Codourey's controllers on the pick-and-place cycle and/or
the thesis's task-space laws on a conveyor target and prints the error
tables (docs/control.md); ``cli.figure`` writes the figures of docs/figures.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from . import checks as checks
from . import plant as cli_plant
from ..control import feasibility
from ..control.controllers import KINDS, PDGains
from ..control.experiments import (CONTROLLER_MODEL, MIN_STEPS_PER_CYCLE, TrackingSetup,
                                  benchmark_cycle, default_plant_model, format_table,
                                  run_tracking, thesis_sim)
from ..control.robustness import compare, format_rows, sweep_cases
from ..control.task_space import LAWS, Estimates, TaskCase, TaskGains, simulate
from ..control.trajectories import joint_reference, pick_and_place
from ..description.params import RobotParams, load_preset, load_robot, preset_path
from ..checking.runtime import check_model_name, generated_model

FIGURES = ("mass-matrix", "tracking", "robustness", "animation")
EXIT_CODES = ("exit codes: 0 success; 1 a closed loop of Codourey's controllers diverged (one "
              "line says when and which controller; the task-space laws list a diverged "
              "case as a row of their table instead), or with --strict a trajectory exceeds the robot "
              "file's [limits]; 2 a bad option or robot file")


def robot_of(args) -> RobotParams:
    return load_robot(args.robot) if args.robot else load_preset(args.preset)


def check_tracking(args) -> None:
    """The options of the pick-and-place runs, named in every error."""
    checks.positive("--cycle-time", args.cycle_time, "s")
    checks.positive("--omega", args.omega, "rad/s")
    checks.positive("--zeta", args.zeta, "(ratio)")
    checks.at_least("--payload-error", args.payload_error, 0.0, "kg")
    checks.at_least("--motor-lag", args.motor_lag, 0.0, "s")
    checks.at_least("--noise", args.noise, 0.0, "rad")
    if args.phase_shift is not None:
        checks.at_least("--phase-shift", args.phase_shift, 0.0, "s")
    if not args.tau_max > 0.0:
        raise ValueError(f"--tau-max = {args.tau_max!r} N m: must be > 0 (leave it out for "
                         "no limit)")
    checks.count("--encoder-counts", args.encoder_counts, 1)
    checks.count("--cycles", args.cycles, 1)
    checks.count("--substeps", args.substeps, 1)
    checks.count("--delay", args.delay, 0)
    checks.count("--seed", args.seed, 0)
    if args.plant_model:
        try:
            check_model_name(args.plant_model)
        except (ValueError, FileNotFoundError) as exc:
            raise ValueError(f"--plant-model = {args.plant_model!r}: {exc}") from None
    per_cycle = args.cycle_time * args.rate
    if per_cycle < MIN_STEPS_PER_CYCLE:
        raise ValueError(f"--cycle-time = {args.cycle_time!r} s at --rate {args.rate:g} Hz: "
                         f"{per_cycle:.3g} control steps per cycle, need >= "
                         f"{MIN_STEPS_PER_CYCLE}")
    checks.steps(f"--cycles {args.cycles} x --cycle-time {args.cycle_time!r} s at --rate "
                 f"{args.rate:g} Hz", args.cycles * per_cycle)
    lag, sub = args.motor_lag, args.substeps
    if np.isfinite(lag) and lag > 0.0 and 1.0 / (sub * args.rate) > 2.5 * lag:
        raise ValueError(f"--rate = {args.rate:g} Hz: too slow for --motor-lag {lag!r} s (the "
                         f"plant's {sub} RK4 steps per period must each be <= 2.5 motor lags: "
                         f"need --rate >= {1.0 / (2.5 * sub * lag):.4g} Hz)")


def _tracking_setup(args, robot: RobotParams, kinds) -> TrackingSetup:
    """The run of the options (checked by the caller, ``_check_tracking``)."""
    plant = cli_plant.plant_config(args)
    return TrackingSetup(robot, cycle_time=args.cycle_time, cycles=args.cycles,
                         payload_error=args.payload_error, gains=PDGains(args.omega, args.zeta),
                         decouple=not args.no_decouple, gravity=args.gravity, plant=plant,
                         plain=cli_plant.plain_of(args, kinds),
                         gear_compensation=cli_plant.gear_comp_of(args, kinds),
                         plant_model=args.plant_model, kinds=tuple(kinds),
                         phase_shift=args.phase_shift,
                         estimate=checks.scaled_robot(robot, args.param_error) if args.param_error
                         else None)


def _estimate_follows(args, estimate: RobotParams | None, traj, t) -> None:
    """The controllers' robot of --param-error reaches the task at the times t (s)."""
    if estimate is None:
        return
    try:
        joint_reference(generated_model(CONTROLLER_MODEL), estimate.as_tuple(), traj, t)
    except ValueError as exc:
        raise ValueError(f"--param-error = {args.param_error!r}: the controllers' robot cannot "
                         f"follow the task: {exc}") from None


def run_tracking_of(args, robot: RobotParams, kinds):
    """``run_tracking`` of the options, the estimate checked first; with
    --friction-comp identify, the friction fit first (printed)."""
    setup = _tracking_setup(args, robot, kinds)
    comp = cli_plant.compensation_of(args, kinds)
    if setup.estimate is not None:
        pp, _ = benchmark_cycle(generated_model(CONTROLLER_MODEL), robot, args.cycle_time)
        _estimate_follows(args, setup.estimate, pick_and_place(pp),
                          np.arange(0.0, args.cycles * args.cycle_time, 1.0 / args.rate))
    return run_tracking(cli_plant.with_compensation(setup, comp))


def limits_of(args):
    """The robot file's [limits] (None, with a note on stderr, when it has none)."""
    limits, note = feasibility.file_limits(Path(args.robot) if args.robot
                                           else preset_path(args.preset), args.strict)
    if note:
        print(note, file=sys.stderr)
    return limits


def report(lines: list[str]) -> bool:
    """Print the excesses on stderr; True when there are any."""
    for line in lines:
        print(line, file=sys.stderr)
    return bool(lines)


def _print_tracking(args, robot: RobotParams, kinds):
    res = run_tracking_of(args, robot, kinds)
    pp = res.trajectory
    print(f"plant: {res.plant_model} (+{args.payload_error} kg payload unknown to the controller); "
          f"controller: delta_model; {1e3 * pp.width:.0f}/{1e3 * pp.height:.0f} mm cycle "
          f"at z = {1e3 * pp.centre[2]:.0f} mm, {pp.cycle_time} s x {args.cycles}, "
          f"{args.rate:.0f} Hz, T_m = {1e3 * args.motor_lag:.1f} ms, shift = "
          f"{1e3 * (args.motor_lag if args.phase_shift is None else args.phase_shift):.1f} ms, "
          f"omega = {args.omega} rad/s, "
          f"decoupled: {not args.no_decouple}, gravity in 1-2: {args.gravity}"
          + cli_plant.describe(res.setup.plant) + cli_plant.describe_controllers(res.setup)
          + (f"; controller parameters scaled by {args.param_error}" if args.param_error else ""))
    print(format_table(res.table))
    print(_peak_torques(res, kinds, args.tau_max))
    return res


def _peak_torques(res, kinds, tau_max: float) -> str:
    """Peak |tau| per controller; with a limit, the command and what was applied."""
    def peak(tau, b):
        return np.max(np.abs(tau[b]))

    if not np.isfinite(tau_max):
        return "peak |tau| per controller (N m): " + ", ".join(
            f"{k} {peak(res.tau, b):.1f}" for b, k in enumerate(kinds))
    return (f"peak |tau| per controller (N m), commanded / applied (limit --tau-max "
            f"{tau_max:g}): " + ", ".join(f"{k} {peak(res.tau, b):.1f} / "
                                         f"{peak(res.tau_applied, b):.1f}"
                                         for b, k in enumerate(kinds)))


def check_thesis(args, rate: float, gains: bool) -> None:
    """The options of the conveyor runs (``gains``: also --kp, --ki, --dc), named
    in every error."""
    checks.positive("--duration", args.duration, "s")
    if args.conveyor_speed is not None:
        checks.positive("--conveyor-speed", args.conveyor_speed, "m/s")
    checks.steps(f"--duration {args.duration!r} s at {rate:g} Hz", args.duration * rate)
    if not gains:
        return
    checks.positive("--kp", args.kp, "1/s")
    if not (np.isfinite(args.ki) and args.ki >= 0.0):
        raise ValueError(f"--ki = {args.ki!r} 1/s^2: must be finite and >= 0")
    if 0.0 in checks.triple(args.dc, "--dc"):
        raise ValueError(f"--dc = {args.dc!r}: every entry must be nonzero (a zero entry of "
                         "D_c removes the feedback on that axis)")


def _thesis_cases(args, sim, laws) -> list[TaskCase]:
    if args.sweep:
        return sweep_cases(sim, tuple(laws))
    estimate = checks.scaled_robot(sim.robot, args.param_error)
    _estimate_follows(args, estimate if args.param_error else None, sim.target,
                      np.arange(0.0, sim.duration, sim.dt))
    est = Estimates(checks.triple(args.dc, "--dc"), checks.triple(args.offset, "--offset"), estimate)
    gains = TaskGains(kp=(args.kp,) * 3, ki=(args.ki,) * 3)
    return [TaskCase(law, gains, est, args.dc) for law in laws]


def _print_thesis(args, robot: RobotParams, laws):
    sim = replace(thesis_sim(robot, duration=args.duration, speed=args.conveyor_speed),
                  dt=1.0 / args.rate)
    res = simulate(sim, _thesis_cases(args, sim, laws))
    v = sim.target.velocity
    print(f"velocity-controlled {args.preset if not args.robot else args.robot}, conveyor "
          f"{np.linalg.norm(v):.3f} m/s, {args.duration} s at {args.rate:.0f} Hz; errors in the "
          "thesis frame (beta0 = -30 deg), mean of the last 10 %")
    print(format_rows(compare(res)))
    return res


def refused(args, robot: RobotParams, limits) -> bool:
    """Under --strict, True (with the excess on stderr) when the pick-and-place
    reference exceeds the limits: nothing is simulated then."""
    if not (args.strict and limits is not None):
        return False
    setup = _tracking_setup(args, robot, KINDS)
    return report([line.replace("warning:", "refused (--strict):", 1)
                    for line in feasibility.planned_reference_excess(setup, limits)])


def check_rate(args) -> None:
    if not (np.isfinite(args.rate) and args.rate > 0.0):
        raise ValueError(f"--rate = {args.rate!r} Hz: must be finite and > 0")


#: Options of each half of ``simulate`` (destinations): refused when no controller
#: of that half runs, as they would change nothing.
TRACKING_OPTIONS = ("cycle_time", "cycles", "payload_error", "omega", "zeta", "no_decouple",
                    "gravity", "motor_lag", "phase_shift", "tau_max", "encoder_counts", "noise",
                    "seed", "plant_model", *cli_plant.PLANT_OPTIONS)
THESIS_OPTIONS = ("duration", "conveyor_speed", "kp", "ki", "dc", "offset", "sweep")
#: What the sweep sets itself, case by case.
SWEEP_SETS = ("kp", "ki", "dc", "offset", "param_error")


def _check_applicable(args, kinds, laws) -> None:
    """Every option given takes effect with these controllers, else ValueError."""
    checks.unused(args, TRACKING_OPTIONS if not kinds else (),
                  f"only Codourey's controllers ({', '.join(KINDS)}) use it, and --controller "
                  "chose none of them")
    checks.unused(args, THESIS_OPTIONS if not laws else (),
                  f"only the task-space laws ({', '.join(LAWS)}) use it, and --controller "
                  f"chose none of them: add e.g. --controller {LAWS[0]}")
    if kinds and "ff-dyn-shift" not in kinds:
        checks.unused(args, ("phase_shift",), "only ff-dyn-shift uses it, and it is not chosen")
    if kinds and not {"pd", "ff-const"} & set(kinds):
        checks.unused(args, ("gravity",), "only pd and ff-const use it (eq. 24 holds gravity), "
                      "and neither is chosen")
    if args.sweep:
        checks.unused(args, SWEEP_SETS if not kinds else ("kp", "ki", "dc", "offset"),
                      "--sweep sets its own, case by case")


def cmd_simulate(args: argparse.Namespace) -> int:
    check_rate(args)
    chosen = args.controller or list(KINDS)
    kinds = [c for c in chosen if c in KINDS]
    laws = [c for c in chosen if c in LAWS]
    _check_applicable(args, kinds, laws)
    robot = robot_of(args)
    if args.param_error:
        checks.scaled_robot(robot, args.param_error)
    if kinds:
        check_tracking(args)
    if laws:
        check_thesis(args, args.rate, gains=not args.sweep)
    limits = limits_of(args)
    if kinds and refused(args, robot, limits):
        return 1
    excess = []
    if kinds:
        res = _print_tracking(args, robot, kinds)
        excess += feasibility.tracking_excess(res, limits) if limits else []
    if laws:
        res = _print_thesis(args, robot, laws)
        excess += feasibility.task_excess(res, limits) if limits else []
    return 1 if report(excess) and args.strict else 0


def add_common_options(sp: argparse.ArgumentParser) -> None:
    sp.add_argument("--robot", help="robot description (TOML); not with --preset")
    sp.add_argument("--preset", default="autonox_rl5", help="robot preset (default autonox_rl5)")
    sp.add_argument("--strict", action="store_true",
                    help="refuse (exit 1) a trajectory over the robot file's [limits]; "
                    "without it, excesses are warnings on stderr")
    sp.add_argument("--rate", type=float, default=1000.0,
                    help="controller rate (Hz), 1000; at least 1 / (5 motor lag)")
    sp.add_argument("--param-error", default="",
                    help="factors on the parameters the controllers believe, e.g. "
                    "l_a=1.08,l_b=0.95 (every controller; the plant keeps the true ones)")
    g = sp.add_argument_group("Codourey's controllers (pick-and-place cycle)")
    g.add_argument("--cycle-time", type=float, default=0.8,
                   help=f"cycle time (s), default 0.8; at least {MIN_STEPS_PER_CYCLE} control "
                   "steps per cycle")
    g.add_argument("--cycles", type=int, default=2,
                   help=f"cycles to run (default 2); cycles x cycle time x rate is at most "
                   f"{checks.MAX_STEPS} control steps")
    g.add_argument("--payload-error", type=float, default=0.5,
                   help="payload the controller does not know (kg, >= 0), default 0.5")
    g.add_argument("--omega", type=float, default=40.0, help="PD bandwidth (rad/s), default 40")
    g.add_argument("--zeta", type=float, default=1.0, help="PD damping ratio, default 1")
    g.add_argument("--no-decouple", action="store_true", help="no mass-matrix decoupling")
    g.add_argument("--gravity", action="store_true", help="gravity feedforward in pd, ff-const")
    g.add_argument("--motor-lag", type=float, default=2e-3,
                   help="current rise T_m (s, >= 0), 0.002")
    g.add_argument("--phase-shift", type=float, default=None,
                   help="feedforward advance of ff-dyn-shift (s), default: --motor-lag (with "
                   "--delay N, --motor-lag + N / --rate takes the delay back)")
    g.add_argument("--tau-max", type=float, default=np.inf, help="torque limit (N m), none")
    g.add_argument("--encoder-counts", type=int, default=2 ** 20,
                   help="counts per revolution (>= 1), 2^20")
    g.add_argument("--noise", type=float, default=2e-6,
                   help="position noise std (rad), 2e-6; every controller sees the same draws")
    g.add_argument("--seed", type=int, default=20261213, help="noise seed (>= 0)")
    g.add_argument("--plant-model", default="",
                   help=f"generated module of the plant (default now: {default_plant_model()})")
    cli_plant.add_plant_options(g)
    t = sp.add_argument_group("the thesis's task-space laws (conveyor target)")
    t.add_argument("--duration", type=float, default=2.4,
                   help=f"run length (s), 2.4; duration x rate is at most {checks.MAX_STEPS} "
                   "control steps")
    t.add_argument("--conveyor-speed", type=float, default=None, help="m/s (default: fits the disc)")
    t.add_argument("--kp", type=float, default=10.0, help="K_p (1/s, > 0), 10")
    t.add_argument("--ki", type=float, default=25.0, help="K_i (1/s^2, >= 0), 25")
    t.add_argument("--dc", default="1,1,1", help="diagonal of D_c (nonzero), e.g. 1.2,0.8,1")
    t.add_argument("--offset", default="0,0,0", help="c_x (m) or c_s (px)")
    t.add_argument("--sweep", action="store_true",
                   help="run the robustness sweep of docs/control.md "
                   "(sets its own --kp, --ki, --dc, --offset and parameter errors)")


OPTION_RULE = ("An option that would change nothing with the chosen controllers (or figure) "
               "is refused with exit 2.")


def add_command(sub) -> None:
    """Register ``simulate``."""
    sp = sub.add_parser("simulate", help="closed-loop simulation; prints the error table",
                        description="closed-loop simulation of Codourey's controllers on a "
                        "pick-and-place cycle and/or the thesis's task-space laws on a "
                        "conveyor target; prints the error tables, writes nothing. "
                        + OPTION_RULE)
    sp.add_argument("--controller", action="append", choices=(*KINDS, *LAWS),
                    help="repeatable; default: the four controllers of Codourey's Fig. 6")
    sp.epilog = EXIT_CODES
    add_common_options(sp)
    sp.set_defaults(func=cmd_simulate)
