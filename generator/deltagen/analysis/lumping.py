"""How wrong is Codourey's lumping?  Lumped against rod model along a fast cycle.

For a robot, the pick-and-place benchmark cycle (control.trajectories, 25 /
305 / 25 mm there and back) is placed on the widest well-conditioned disc of
its workspace (control.experiments.benchmark_cycle; shrunk where it does not
fit) and run in ``cycle_time`` s at full size (times scale with the square
root of the size, so the accelerations are those of the full cycle).  Along it

    share_peak = max |tau_lumped - tau_rod| / max |tau_rod|,
    share_rms  = rms (tau_lumped - tau_rod) / max |tau_rod|,

over all samples and axes, with tau from each model's emitted inverse dynamics
(rod: forearms as uniform rods, the reference; lumped: Codourey's 2/3 - 1/3
split, r_forearm of the robot).  The same shares over seeded random states
(q-dot up to 3 rad/s, q-ddot up to 30 rad/s^2) and for gravity alone complete
the picture; the rod model's forearm forces along the cycle show whether a
spring-held joint is unloaded (a negative force is compression).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

from ..control import experiments, trajectories
from ..description.params import RobotParams

FULL_CYCLE_TIME = 0.5  # s, at full size (peak plate acceleration ~72 m/s^2)


@dataclass(frozen=True)
class LumpingError:
    """Shares (1) of the peak rod-model torque; peak torque (N m) and plate
    acceleration (m/s^2) of the cycle; forearm force range (N) of the rod model."""

    name: str
    cycle_peak: float
    cycle_rms: float
    random_peak: float
    random_rms: float
    gravity_peak: float
    peak_torque: float
    peak_acceleration: float
    scale: float
    force_range: tuple[float, float]


def _shares(tau_l: np.ndarray, tau_r: np.ndarray) -> tuple[float, float]:
    diff = tau_l - tau_r
    peak = float(np.max(np.abs(tau_r)))
    return float(np.max(np.abs(diff))) / peak, float(np.sqrt(np.mean(diff ** 2))) / peak


def cycle(lumped: ModuleType, robot: RobotParams, cycle_time: float = FULL_CYCLE_TIME,
          samples: int = 2001):
    """(joint reference of one period, scale) of the fast benchmark cycle for the robot,
    placed by ``control.experiments.benchmark_cycle``; time scaled by sqrt(scale)."""
    _, scale = experiments.benchmark_cycle(lumped, robot, cycle_time)
    cfg, _ = experiments.benchmark_cycle(lumped, robot, cycle_time * np.sqrt(scale))
    t = np.linspace(0.0, cfg.cycle_time, samples)
    return trajectories.joint_reference(lumped, robot.as_tuple(),
                                        trajectories.pick_and_place(cfg), t), scale


def random_states(lumped: ModuleType, p, n: int = 2000, seed: int = 20261213):
    """Seeded (q, q-dot, q-ddot) with a valid fk: q in [-0.5, 1.2] rad."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-0.5, 1.2, size=(4 * n, 3))
    q = q[np.all(np.isfinite(lumped.inverse_dynamics(p, q, 0 * q, 0 * q)), axis=-1)][:n]
    return q, rng.uniform(-3.0, 3.0, q.shape), rng.uniform(-30.0, 30.0, q.shape)


def lumping_error(name: str, robot: RobotParams, lumped: ModuleType, rod: ModuleType,
                  cycle_time: float = FULL_CYCLE_TIME) -> LumpingError:
    """All figures of the module docstring for one robot."""
    p = robot.as_tuple()
    ref, scale = cycle(lumped, robot, cycle_time)
    tau_l = lumped.inverse_dynamics(p, ref.q, ref.qd, ref.qdd)
    tau_r = rod.inverse_dynamics(p, ref.q, ref.qd, ref.qdd)
    c_peak, c_rms = _shares(tau_l, tau_r)
    q, qd, qdd = random_states(lumped, p)
    r_peak, r_rms = _shares(lumped.inverse_dynamics(p, q, qd, qdd),
                            rod.inverse_dynamics(p, q, qd, qdd))
    x = lumped.fk(p, q)
    g_peak, _ = _shares(lumped.gravity(p, q, x), rod.gravity(p, q, x))
    forces = rod.forearm_force(p, ref.q, ref.qd, ref.qdd)
    return LumpingError(name, c_peak, c_rms, r_peak, r_rms, g_peak,
                        float(np.max(np.abs(tau_r))),
                        float(np.max(np.linalg.norm(ref.xdd, axis=-1))), scale,
                        (float(np.min(forces)), float(np.max(forces))))


def markdown_table(rows: list[LumpingError]) -> str:
    """The table of docs/lumping.md, two significant digits."""
    head = ("| robot | cycle: peak | cycle: RMS | random states: peak | random: RMS | "
            "gravity alone: peak | peak torque (N m) | peak plate acc. (m/s²) | "
            "cycle size | rod forearm force (N) |\n|---|---|---|---|---|---|---|---|---|---|")
    lines = [head]
    for r in rows:
        lines.append(
            f"| {r.name} | {100 * r.cycle_peak:.2g} % | {100 * r.cycle_rms:.2g} % | "
            f"{100 * r.random_peak:.2g} % | {100 * r.random_rms:.2g} % | "
            f"{100 * r.gravity_peak:.2g} % | {r.peak_torque:.3g} | {r.peak_acceleration:.3g} | "
            f"{r.scale:.2g} | {r.force_range[0]:.3g} .. {r.force_range[1]:.3g} |")
    return "\n".join(lines)


PRESETS = ("autonox_rl5", "irb360_like", "clavel_delta", "hobby_delta")


def preset_rows(cycle_time: float = FULL_CYCLE_TIME) -> list[LumpingError]:
    """``lumping_error`` of every preset with the emitted modules of generated/."""
    from ..description.params import load_preset
    from ..checking.runtime import generated_model

    lumped, rod = generated_model("delta_model"), generated_model("delta_rod_model")
    return [lumping_error(n, load_preset(n), lumped, rod, cycle_time) for n in PRESETS]


def cycle_torques(robot: RobotParams, lumped: ModuleType, rod: ModuleType,
                  cycle_time: float = FULL_CYCLE_TIME):
    """(t (n,) s, tau_lumped (n, 3), tau_rod (n, 3)) N m along one fast cycle."""
    ref, _ = cycle(lumped, robot, cycle_time)
    p = robot.as_tuple()
    return (ref.t, lumped.inverse_dynamics(p, ref.q, ref.qd, ref.qdd),
            rod.inverse_dynamics(p, ref.q, ref.qd, ref.qdd))


def lumping_figure(out, cycle_time: float = FULL_CYCLE_TIME):
    """PNG at ``out``: tau_lumped - tau_rod along the fast cycle, per axis, in % of
    the peak rod-model torque, one panel per preset (matplotlib, Agg canvas)."""
    from pathlib import Path

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from ..description.params import load_preset
    from ..checking.runtime import generated_model

    lumped, rod = generated_model("delta_model"), generated_model("delta_rod_model")
    fig = Figure(figsize=(9.0, 6.0))
    for k, name in enumerate(PRESETS):
        t, tau_l, tau_r = cycle_torques(load_preset(name), lumped, rod, cycle_time)
        share = 100.0 * (tau_l - tau_r) / np.max(np.abs(tau_r))
        ax = fig.add_subplot(2, 2, k + 1)
        for i in range(3):
            ax.plot(t / t[-1], share[:, i], lw=1.0, label=f"motor {i + 1}")
        peak, rms = _shares(tau_l, tau_r)
        ax.set_title(f"{name}: peak {100 * peak:.2g} %, RMS {100 * rms:.2g} %", fontsize=9)
        ax.set_xlabel("time / cycle time", fontsize=8)
        ax.set_ylabel("lumped - rod (% of peak torque)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    fig.axes[0].legend(fontsize=7)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(out, dpi=110, metadata={"Software": None})
    return out


TABLE_START = "<!-- lumping table: generated by deltagen lumping --update-docs -->\n"
TABLE_END = "<!-- end of lumping table -->"
#: The page that publishes the table, in a source checkout (``--update-docs``).
DOC_PAGE = Path("docs") / "lumping.md"


def documented_table(text: str) -> str:
    """The table between the page's markers (ValueError if they are missing)."""
    try:
        start = text.index(TABLE_START) + len(TABLE_START)
        end = text.index(TABLE_END, start)
    except ValueError:
        raise ValueError(f"no lumping table between {TABLE_START.strip()!r} "
                         f"and {TABLE_END!r}") from None
    return text[start:end].strip()


def update_documented_table(path, table: str) -> bool:
    """Replace the page's table by ``table``; True if the file changed."""
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    old = documented_table(text)
    if old == table:
        return False
    path.write_text(text.replace(old, table, 1), encoding="utf-8")
    return True


def cycle_excess(cycle_time: float = FULL_CYCLE_TIME) -> list[str]:
    """Where each preset's fast cycle exceeds its robot file's [limits] (the rod
    model's torque and the reference speed): the comparison runs at a deliberately
    fast pace, and says so rather than pass it off as a cycle the robot can run."""
    from ..description.limits import load_limits, violations
    from ..description.params import load_preset, preset_path
    from ..checking.runtime import generated_model

    lumped, rod = generated_model("delta_model"), generated_model("delta_rod_model")
    lines = []
    for name in PRESETS:
        robot = load_preset(name)
        ref, _ = cycle(lumped, robot, cycle_time)
        tau = rod.inverse_dynamics(robot.as_tuple(), ref.q, ref.qd, ref.qdd)
        lines += [f"deltagen: warning: {name}'s {cycle_time} s comparison cycle exceeds its "
                  f"motor limits: {e.sentence()}"
                  for e in violations(load_limits(preset_path(name)), ref.t, ref.qd, tau)]
    return lines
