"""An animated GIF of the fast pick-and-place cycle (``deltagen figure animation``).

Left: the robot in 3-D (base, arms, forearms and plate drawn from the kernels'
fk, the plate's path traced); middle: the plate's path seen from the side;
right: the motor torques of the lumped model along the cycle with a cursor at
the frame's time.  The cycle is the one of the
report and the benchmarks (``lumping.cycle``), shown slowed down.  Drawn with
matplotlib's object API and written by its PillowWriter (Pillow comes with
matplotlib).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..description.params import RobotParams
from ..derivation.symbols import ARM_ANGLES

_PHI = np.array([float(a) for a in ARM_ANGLES])


def robot_points(robot: RobotParams, q, x) -> dict[str, np.ndarray]:
    """The drawn points (m) for joint angles q (3,) rad and plate position x = fk(q):
    motors (3, 3) on the base circle r_a, elbows (3, 3) at l_a from them, plate
    joints (3, 3) at r_b from x (each forearm runs elbow -> plate joint, length l_b)."""
    c, s = np.cos(_PHI), np.sin(_PHI)
    radial = robot.r_a + robot.l_a * np.cos(q)
    motors = np.stack([robot.r_a * c, robot.r_a * s, np.zeros(3)], -1)
    elbows = np.stack([radial * c, radial * s, -robot.l_a * np.sin(q)], -1)
    joints = np.asarray(x, dtype=float) + np.stack([robot.r_b * c, robot.r_b * s,
                                                    np.zeros(3)], -1)
    return {"motors": motors, "elbows": elbows, "joints": joints}


def _loop(points: np.ndarray) -> np.ndarray:
    return np.vstack([points, points[:1]])


def cycle_animation(robot: RobotParams, name: str, out: Path, frames: int = 48,
                    slow_down: float = 5.0) -> Path:
    """Write the GIF of one cycle (``frames`` frames, ``slow_down`` x real time) to out."""
    from matplotlib.animation import PillowWriter
    from matplotlib.figure import Figure

    from .lumping import cycle
    from ..checking.runtime import generated_model

    lumped = generated_model("delta_model")
    p = robot.as_tuple()
    ref, _ = cycle(lumped, robot)
    x = lumped.fk(p, ref.q)
    tau = lumped.inverse_dynamics(p, ref.q, ref.qd, ref.qdd)
    picks = np.linspace(0, len(ref.t) - 1, frames, endpoint=False).round().astype(int)
    fig = Figure(figsize=(11.0, 3.9), dpi=72, layout="constrained")
    grid = fig.add_gridspec(1, 3, width_ratios=(1.3, 0.9, 1.1))
    ax3d = fig.add_subplot(grid[0], projection="3d")
    ax_path = fig.add_subplot(grid[1])
    ax_tau = fig.add_subplot(grid[2])
    mm = 1e3
    ax_path.plot(x[:, 0] * mm, x[:, 2] * mm, color="tab:red", lw=1)
    ax_path.set_xlabel("plate x (mm)")
    ax_path.set_ylabel("plate z (mm)")
    ax_path.set_title("plate path, side view", fontsize=9)
    dot = ax_path.plot([], [], "o", color="tab:green")[0]
    for i, colour in enumerate(("tab:blue", "tab:orange", "tab:green")):
        ax_tau.plot(ref.t, tau[:, i], color=colour, lw=1.2, label=f"motor {i + 1}")
    ax_tau.set_xlabel("time in the cycle (s)")
    ax_tau.set_ylabel("motor torque, lumped model (N m)")
    ax_tau.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    cursor = ax_tau.axvline(0.0, color="0.3", lw=1)
    ax3d.plot(*(x * mm).T, color="tab:red", lw=0.8)
    first = robot_points(robot, ref.q[0], x[0])
    ax3d.plot(*(_loop(first["motors"]) * mm).T, color="0.4", lw=2)
    arms = [ax3d.plot([], [], [], color="tab:blue", lw=2)[0] for _ in range(3)]
    forearms = [ax3d.plot([], [], [], color="tab:orange", lw=1.2)[0] for _ in range(3)]
    plate = ax3d.plot([], [], [], color="tab:green", lw=2)[0]
    _frame_axes(ax3d, robot, x, mm)
    writer = PillowWriter(fps=max(1, round(frames / (ref.t[-1] * slow_down))))
    with writer.saving(fig, str(out), dpi=72):
        for k in picks:
            pts = robot_points(robot, ref.q[k], x[k])
            for i in range(3):
                arms[i].set_data_3d(*(np.stack([pts["motors"][i], pts["elbows"][i]]) * mm).T)
                forearms[i].set_data_3d(*(np.stack([pts["elbows"][i], pts["joints"][i]])
                                          * mm).T)
            plate.set_data_3d(*(_loop(pts["joints"]) * mm).T)
            cursor.set_xdata([ref.t[k]] * 2)
            dot.set_data([x[k, 0] * mm], [x[k, 2] * mm])
            fig.suptitle(f"{name}: pick-and-place cycle, t = {ref.t[k]:.3f} s "
                         f"({slow_down:g}x slowed down)", fontsize=10)
            writer.grab_frame()
    return out


def _frame_axes(ax, robot: RobotParams, x: np.ndarray, mm: float) -> None:
    """Equal scales on the three axes, the whole robot in view, labelled in mm."""
    half = (robot.r_a + robot.l_a) * mm
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_zlim(float(x[:, 2].min()) * mm - 0.1 * half, 0.25 * half)
    ax.set_box_aspect((2 * half, 2 * half, 0.25 * half - float(x[:, 2].min()) * mm
                       + 0.1 * half), zoom=0.9)
    ax.set_xlabel("x (mm)", fontsize=8)
    ax.set_ylabel("y (mm)", fontsize=8)
    ax.set_zlabel("z (mm)", fontsize=8)
    ax.tick_params(labelsize=6)
    ax.view_init(elev=24, azim=-75)
