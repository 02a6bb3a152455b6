"""Command ``deltagen loop``: gain and phase margins and the closed-loop bandwidth of
the sampled joint loop of Codourey's decoupled PD (control/loop.py), optionally
checked against simulation (control/loop_sim.py)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from . import checks
from ..control.loop import JointLoop, format_margins, margins
from ..description.limits import load_gearbox
from ..description.params import RobotDescriptionError, load_preset, load_robot, preset_path
from ..checking.runtime import generated_model


def _loop(args) -> JointLoop:
    checks.positive("--omega", args.omega, "rad/s")
    checks.positive("--zeta", args.zeta, "(ratio)")
    checks.positive("--rate", args.rate, "Hz")
    checks.at_least("--motor-lag", args.motor_lag, 0.0, "s")
    checks.count("--delay", args.delay, 0)
    return JointLoop(omega=args.omega, zeta=args.zeta, dt=1.0 / args.rate,
                     motor_lag=args.motor_lag, delay=args.delay)


def _robot_state(args):
    """(model, p, q0, z): the lumped model, the robot of --robot/--preset, the joints
    at the centre of its usable disc and that height (m)."""
    from ..control.workspace import usable_disc

    robot = load_robot(args.robot) if args.robot else load_preset(args.preset)
    model, p = generated_model("delta_model"), robot.as_tuple()
    z, _ = usable_disc(model, p)
    return model, p, model.ik(p, np.array([0.0, 0.0, z])), z


def cmd_loop(args: argparse.Namespace) -> int:
    if not (args.check or args.gearbox):
        checks.unused(args, ("robot", "preset"), "only --check and --gearbox use a robot")
    if not args.gearbox:
        checks.unused(args, ("encoder",), "only a gearbox has a motor side apart from the link")
    checks.exclusive(args, ("robot", "preset"), "the robot of --check and --gearbox")
    loop = _loop(args)
    state = _robot_state(args) if (args.check or args.gearbox) else None
    if args.gearbox:
        from ..control.loop_sim import two_mass_loop

        path = Path(args.robot) if args.robot else preset_path(args.preset)
        try:
            gearbox = load_gearbox(path)
        except RobotDescriptionError as exc:
            raise ValueError(f"--gearbox: {exc}") from None
        loop = two_mass_loop(*state[:3], loop, gearbox, args.encoder or "motor")
    m = margins(loop)
    print(format_margins(loop, m))
    if not args.check:
        return 0
    from ..control.loop_sim import simulated_margins

    model, p, q0, z = state
    if m.gain_margin <= 1.0:
        raise ValueError(f"--check: the loop is unstable at its gains (gain margin "
                         f"{m.gain_margin:.4g} < 1); nothing to compare")
    limit, bw = simulated_margins(model, p, q0, loop, m.gain_margin,
                                  duration=0.35 if np.isinf(loop.stiffness) else 0.8)
    print(f"simulated ({args.robot or args.preset}, lumped model, at the centre of the usable "
          f"disc z = {1e3 * z:.0f} mm; 1 urad and 0.1 mrad steps): unstable from gains x "
          f"{limit:.4g} (predicted {m.gain_margin:.4g}), step-response bandwidth {bw:.4g} "
          f"rad/s (predicted {m.bandwidth:.4g})")
    return 0


def add_command(sub) -> None:
    """Register ``loop``."""
    sp = sub.add_parser("loop", help="margins and bandwidth of the sampled joint PD loop",
                        description="gain and phase margins and the closed-loop bandwidth of "
                        "the decoupled joint PD of `deltagen simulate` (per joint: 1/s^2 with "
                        "the motor lag, zero-order hold, the delay), from the discrete-time "
                        "loop transfer function; --check compares them with simulation")
    sp.add_argument("--omega", type=float, default=40.0, help="PD bandwidth (rad/s), 40")
    sp.add_argument("--zeta", type=float, default=1.0, help="PD damping ratio, 1")
    sp.add_argument("--rate", type=float, default=1000.0, help="controller rate (Hz), 1000")
    sp.add_argument("--motor-lag", type=float, default=2e-3, help="current rise T_m (s), 0.002")
    sp.add_argument("--delay", type=int, default=0, help="computation delay (ticks), 0")
    sp.add_argument("--check", action="store_true",
                    help="also simulate: the gain factor at which the loop goes unstable and "
                    "the step response's bandwidth (about a minute)")
    sp.add_argument("--gearbox", action="store_true",
                    help="the two-mass drive of the robot file's [gearbox] (J_l of a step on "
                    "every joint at the centre of the usable disc)")
    sp.add_argument("--encoder", choices=("motor", "link"), default=None,
                    help="with --gearbox: what the encoder reads (default motor)")
    sp.add_argument("--robot", help="robot file for --check and --gearbox; not with --preset")
    sp.add_argument("--preset", default="autonox_rl5",
                    help="preset for --check and --gearbox (autonox_rl5)")
    sp.set_defaults(func=cmd_loop)
