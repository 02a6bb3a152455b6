"""Command ``deltagen loop``: gain and phase margins and the closed-loop bandwidth of
the sampled joint loop of Codourey's decoupled PD (control/loop.py), optionally
checked against simulation (control/loop_sim.py)."""

from __future__ import annotations

import argparse

import numpy as np

from . import checks
from ..control.loop import JointLoop, format_margins, margins
from ..description.params import load_preset, load_robot
from ..checking.runtime import generated_model


def _loop(args) -> JointLoop:
    checks.positive("--omega", args.omega, "rad/s")
    checks.positive("--zeta", args.zeta, "(ratio)")
    checks.positive("--rate", args.rate, "Hz")
    checks.at_least("--motor-lag", args.motor_lag, 0.0, "s")
    checks.count("--delay", args.delay, 0)
    return JointLoop(omega=args.omega, zeta=args.zeta, dt=1.0 / args.rate,
                     motor_lag=args.motor_lag, delay=args.delay)


def cmd_loop(args: argparse.Namespace) -> int:
    if not args.check:
        checks.unused(args, ("robot", "preset"), "only --check simulates a robot")
    checks.exclusive(args, ("robot", "preset"), "the robot of --check")
    loop = _loop(args)
    m = margins(loop)
    print(format_margins(loop, m))
    if not args.check:
        return 0
    from ..control.loop_sim import simulated_margins
    from ..control.workspace import usable_disc

    robot = load_robot(args.robot) if args.robot else load_preset(args.preset)
    model, p = generated_model("delta_model"), robot.as_tuple()
    z, _ = usable_disc(model, p)
    q0 = model.ik(p, np.array([0.0, 0.0, z]))
    limit, bw = simulated_margins(model, p, q0, loop, m.gain_margin)
    print(f"simulated ({args.robot or args.preset}, lumped model, at the centre of the usable "
          f"disc z = {1e3 * z:.0f} mm; 1 urad and 0.1 mrad steps): unstable from gains x "
          f"{limit:.4g} "
          f"(predicted {m.gain_margin:.4g}), step-response bandwidth {bw:.4g} rad/s "
          f"(predicted {m.bandwidth:.4g})")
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
    sp.add_argument("--robot", help="robot file for --check; not with --preset")
    sp.add_argument("--preset", default="autonox_rl5", help="preset for --check (autonox_rl5)")
    sp.set_defaults(func=cmd_loop)
