"""The runs behind the tables of docs/control.md: Codourey's four controllers on a fast
pick-and-place cycle (his Fig. 6), and the mass matrix over a horizontal cut
(his Fig. 4).  The thesis's robustness sweep lives in ``task_space``.

Plant and controller models differ on purpose: the plant integrates the
forward dynamics of ``plant_model`` (the forearms-as-rods model when it has
been generated, otherwise the lumped model) with the true parameters, the
controller uses the lumped ``delta_model`` with its own (possibly wrong)
parameters, e.g. an unknown payload.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from types import ModuleType

import numpy as np

from ..description.params import RobotParams
from ..checking.runtime import GENERATED_DIR, generated_model
from .camera import StereoCamera
from .controllers import CodoureyBank, CodoureyConfig, PDGains, ReferenceSamples, constant_inertia
from .friction import FrictionConfig, FrictionFit, fit_friction
from .plant import DivergedError, Plant, PlantConfig
from .task_space import TaskSim
from .trajectories import (CartesianTrajectory, PickPlaceConfig, conveyor, joint_reference,
                           pick_and_place)
from .workspace import benchmark_scale, usable_disc

CONTROLLER_MODEL = "delta_model"
ROD_MODEL = "delta_rod_model"
#: Fewest control steps per pick-and-place cycle: below, the run says nothing.
MIN_STEPS_PER_CYCLE = 100


def default_plant_model() -> str:
    """``delta_rod_model`` when generated/python/delta_rod_model.py exists, else ``delta_model``."""
    return ROD_MODEL if (GENERATED_DIR / "python" / f"{ROD_MODEL}.py").is_file() else CONTROLLER_MODEL


@dataclass(frozen=True)
class TrackingSetup:
    """One tracking experiment.

    robot: true parameters of the plant.  payload_error: mass (kg) the plant
    carries that the controller does not know (added to the plant's m_payload).
    cycle_time: pick-and-place cycle (s); cycles: how many to run.
    plant_model: generated module of the plant ('' picks ``default_plant_model``).
    phase_shift: advance of ``ff-dyn-shift`` (s); None: the motor lag T_m (Codourey).
    estimate: the parameters the controllers believe (their model, their joint
    reference, the cycle's inverse kinematics); None: the true ``robot``.  The
    cycle is placed on the true robot's usable disc either way.
    plain: controllers of ``kinds`` that run without the mass-matrix decoupling
    even when ``decouple`` is on (Codourey's plain PD against the decoupled
    dynamic feedforward: plain=("pd",)).
    friction_compensation: the friction model the feedforward laws (ff-const,
    ff-dyn, ff-dyn-shift) add (all zero: none); the PD stays without.
    gear_compensation: the feedforward laws advance their motor reference by the
    gearbox deflection of their torque, with the plant's stiffness (needs
    ``plant.gearbox``).

    Every controller of ``kinds`` sees the same measurement noise (the plant
    runs with ``common_noise``): a controller's results are the same, bit for
    bit, whichever other controllers run beside it.
    """

    robot: RobotParams
    cycle_time: float = 0.8
    cycles: int = 2
    payload_error: float = 0.5
    gains: PDGains = PDGains()
    decouple: bool = True
    gravity: bool = False
    plant: PlantConfig = PlantConfig(noise_std=2e-6)
    plant_model: str = ""
    kinds: tuple[str, ...] = ("pd", "ff-const", "ff-dyn", "ff-dyn-shift")
    phase_shift: float | None = None
    estimate: RobotParams | None = None
    plain: tuple[str, ...] = ()
    friction_compensation: FrictionConfig = FrictionConfig()
    gear_compensation: bool = False

    def __post_init__(self) -> None:
        if self.gear_compensation and self.plant.gearbox is None:
            raise ValueError("TrackingSetup.gear_compensation: the plant has no gearbox "
                             "(PlantConfig.gearbox) to compensate")
        unknown = [k for k in self.plain if k not in self.kinds]
        if unknown:
            raise ValueError(f"TrackingSetup.plain = {self.plain!r}: {', '.join(unknown)} not "
                             f"among the kinds run ({', '.join(self.kinds)})")
        if int(self.cycles) != self.cycles or self.cycles < 1:
            raise ValueError(f"TrackingSetup.cycles = {self.cycles!r}: must be an integer >= 1")
        if not (np.isfinite(self.cycle_time) and self.cycle_time > 0.0):
            raise ValueError(f"TrackingSetup.cycle_time = {self.cycle_time!r} s: must be finite "
                             "and > 0")
        if self.cycle_time / self.plant.dt < MIN_STEPS_PER_CYCLE:
            raise ValueError(
                f"TrackingSetup.cycle_time = {self.cycle_time!r} s with plant.dt = "
                f"{self.plant.dt!r} s: {self.cycle_time / self.plant.dt:.3g} control steps per "
                f"cycle, need >= {MIN_STEPS_PER_CYCLE}")
        if not self.payload_error >= 0.0:
            raise ValueError(f"TrackingSetup.payload_error = {self.payload_error!r} kg: must be >= 0")


@dataclass
class TrackingResult:
    """Logs of a run: t (N,), per controller b: q (B, N, 3) plant joints, x (B, N, 3)
    plate (plant fk), tau (B, N, 3) the controllers' commands, tau_applied (B, N, 3)
    the commands after the plant's saturation at +-tau_max and its delay (what
    drives the motor lag from tick k on), q_meas, qd_meas (B, N, 3) what the
    controller saw; the reference (now and phase-shifted); tau_motor (B, N, 3) the
    motor torque at each tick (after the lag: what a current sensor would show);
    and the table."""

    setup: TrackingSetup
    plant_model: str
    trajectory: PickPlaceConfig | None
    scale: float
    t: np.ndarray
    q_ref: np.ndarray
    x_ref: np.ndarray
    q: np.ndarray
    x: np.ndarray
    tau: np.ndarray
    q_meas: np.ndarray
    qd_meas: np.ndarray
    refs: ReferenceSamples
    tau_applied: np.ndarray
    tau_motor: np.ndarray | None = None
    table: list[dict] = field(default_factory=list)


def benchmark_cycle(model: ModuleType, robot: RobotParams,
                    cycle_time: float) -> tuple[PickPlaceConfig, float]:
    """The pick-and-place cycle with its top on the usable disc of the robot
    (``usable_disc``), shrunk by ``benchmark_scale`` if 305 mm do not fit.
    Returns (config, scale)."""
    z, radius = usable_disc(model, robot.as_tuple())
    s = benchmark_scale(radius)
    return PickPlaceConfig(centre=(0.0, 0.0, z - 0.025 * s), cycle_time=cycle_time,
                           width=0.305 * s, height=0.025 * s), s


def _error_table(kinds, q, x, q_ref, x_ref) -> list[dict]:
    eq = q - q_ref[None]
    ex = np.linalg.norm(x - x_ref[None], axis=-1)
    rows = []
    for b, kind in enumerate(kinds):
        rows.append({"controller": kind,
                     "rms_joint_mrad": 1e3 * float(np.sqrt(np.mean(eq[b] ** 2))),
                     "peak_joint_mrad": 1e3 * float(np.max(np.abs(eq[b]))),
                     "rms_plate_mm": 1e3 * float(np.sqrt(np.mean(ex[b] ** 2))),
                     "peak_plate_mm": 1e3 * float(np.max(ex[b]))})
    return rows


def run_tracking(setup: TrackingSetup, traj: CartesianTrajectory | None = None) -> TrackingResult:
    """Simulate every controller of ``setup.kinds`` side by side on the benchmark
    cycle (or on ``traj``, for cycles x cycle_time seconds; then ``trajectory``
    of the result is None) and tabulate RMS and peak tracking errors (joints,
    plate)."""
    ctrl_model = generated_model(CONTROLLER_MODEL)
    plant_name = setup.plant_model or default_plant_model()
    plant_model = generated_model(plant_name)
    pp, scale = None, 1.0
    if traj is None:
        pp, scale = benchmark_cycle(ctrl_model, setup.robot, setup.cycle_time)
        traj = pick_and_place(pp)
    p_ctrl = (setup.robot if setup.estimate is None else setup.estimate).as_tuple()
    p_plant = replace(setup.robot, m_payload=setup.robot.m_payload + setup.payload_error).as_tuple()
    dt, n = setup.plant.dt, int(round(setup.cycles * setup.cycle_time / setup.plant.dt))
    t = np.arange(n + 1) * dt
    configs = [CodoureyConfig(kind=k, gains=setup.gains,
                              decouple=setup.decouple and k not in setup.plain,
                              gravity=setup.gravity,
                              phase_shift=(setup.plant.motor_lag if setup.phase_shift is None
                                           else setup.phase_shift),
                              friction=(setup.friction_compensation if k != "pd"
                                        else FrictionConfig()),
                              gear_stiffness=(setup.plant.gearbox.stiffness
                                              if setup.gear_compensation and k != "pd"
                                              else float("inf"))) for k in setup.kinds]
    shift = next((c.phase_shift for c in configs if c.kind == "ff-dyn-shift"), 0.0)
    refs = ReferenceSamples(joint_reference(ctrl_model, p_ctrl, traj, t),
                            joint_reference(ctrl_model, p_ctrl, traj, t + shift))
    bank = CodoureyBank(ctrl_model, p_ctrl, configs, constant_inertia(ctrl_model, p_ctrl, refs.now))
    b = len(configs)
    plant = Plant(plant_model, p_plant, replace(setup.plant, common_noise=True),
                  np.repeat(refs.now.q[:1], b, 0), np.zeros((b, 3)))
    plant.hold_torque()
    q_log, tau_log, qm_log, qdm_log, motor_log = (np.empty((b, n + 1, 3)) for _ in range(5))
    q_log[:, 0], motor_log[:, 0] = plant.q, plant.tau
    for k in range(n + 1):
        q_m, qd_m = plant.measure()
        if k == 0:
            qd_m = np.zeros_like(qd_m)
        qm_log[:, k], qdm_log[:, k] = q_m, qd_m
        tau_log[:, k] = bank.command(refs, k, q_m, qd_m)[0]
        if k == n:
            break
        _step(plant, tau_log[:, k], t[k + 1], setup.kinds)
        q_log[:, k + 1], motor_log[:, k + 1] = plant.q, plant.tau
    x_log = plant_model.fk(p_plant, q_log)
    res = TrackingResult(setup, plant_name, pp, scale, t, refs.now.q, refs.now.x, q_log, x_log,
                         tau_log, qm_log, qdm_log, refs,
                         _applied(plant, tau_log, motor_log[:, 0], setup.plant.delay),
                         motor_log)
    res.table = _error_table(setup.kinds, q_log, x_log, refs.now.q, refs.now.x)
    return res


#: Base parameters of the lumped model's regressor kernel (Codourey eq. 16-18).
LUMPED_BASE = ("I_b", "m_nt", "mb_rgb")


def identify_friction(setup: TrackingSetup, kind: str = "ff-dyn-shift",
                      smoothing: float = 0.01) -> FrictionFit:
    """The friction of ``setup``'s plant as the controllers could identify it: one
    run of ``kind`` (without friction compensation) on the benchmark cycle, then
    ``fit_friction`` on what a drive records, the measured joint angles and the
    motor torques, with the controllers' geometry (their estimate)."""
    run = run_tracking(replace(setup, kinds=(kind,), plain=(),
                               friction_compensation=FrictionConfig(), gear_compensation=False))
    p_ctrl = (setup.robot if setup.estimate is None else setup.estimate).as_tuple()
    return fit_friction(generated_model(CONTROLLER_MODEL), p_ctrl, run.t, run.q_meas[0],
                        run.tau_motor[0], LUMPED_BASE, smoothing=smoothing)


def _applied(plant: Plant, tau_log: np.ndarray, tau0: np.ndarray, delay: int) -> np.ndarray:
    """The saturated commands as the plant applies them: shifted by ``delay`` ticks,
    the torque held at the start (tau0, (B, 3)) before."""
    out = plant.saturate(tau_log)
    d = min(delay, out.shape[1])
    if d:
        out = np.concatenate([np.repeat(tau0[:, None], d, 1), out[:, :out.shape[1] - d]], axis=1)
    return out


def _step(plant: Plant, tau_cmd: np.ndarray, t_next: float, kinds: tuple[str, ...]) -> None:
    """``plant.step``; a divergence names the time and the controllers."""
    try:
        plant.step(tau_cmd)
    except DivergedError as exc:
        names = ", ".join(kinds[b] for b in exc.rows)
        raise DivergedError(f"the closed loop diverged before t = {t_next:.4g} s (controller "
                            f"{names}): the plant left its assembly or met a singularity",
                            exc.rows) from None


def format_table(rows: list[dict]) -> str:
    """The error table as Markdown, with each RMS error's factor against ``pd``."""
    base = next((r["rms_joint_mrad"] for r in rows if r["controller"] == "pd"), None)
    lines = ["| controller | RMS joint (mrad) | peak joint (mrad) | RMS plate (mm) | "
             "peak plate (mm) | PD / this (RMS joint) |", "|---|---:|---:|---:|---:|---:|"]
    for r in rows:
        factor = f"{base / r['rms_joint_mrad']:.2f}" if base else "-"
        lines.append(f"| {r['controller']} | {r['rms_joint_mrad']:.3f} | {r['peak_joint_mrad']:.3f} | "
                     f"{r['rms_plate_mm']:.3f} | {r['peak_plate_mm']:.3f} | {factor} |")
    return "\n".join(lines)


@dataclass(frozen=True)
class MassMatrixCut:
    """M over a horizontal cut: grid xs, ys (m), height z (m), M (n, n, 3, 3)
    with NaN where unreachable; summary numbers over the reachable points."""

    xs: np.ndarray
    ys: np.ndarray
    z: float
    m: np.ndarray
    diag_ratio: float
    coupling_ratio: float
    coupling_mean_ratio: float


def mass_matrix_cut(robot: RobotParams, n: int = 26, z: float | None = None,
                    half_width: float | None = None) -> MassMatrixCut:
    """Codourey's Fig. 4 on this robot: M at the n x n grid of a horizontal cut.

    Default height and extent: the usable disc (``usable_disc``) and the
    square inscribed in it (Codourey: z = -230 mm, +-250 mm, 26 x 26).
    diag_ratio: max / min of the diagonal entries over the cut (his ~2).
    coupling_ratio: max over the cut of max_ij |M_ij| / M_ii (i != j);
    coupling_mean_ratio: its mean over the cut.
    """
    if n < 2:
        raise ValueError(f"n = {n!r}: the grid needs at least 2 points per side")
    model, p = generated_model(CONTROLLER_MODEL), robot.as_tuple()
    if z is None or half_width is None:
        z0, radius = usable_disc(model, p)
        z = z0 if z is None else z
        half_width = radius / np.sqrt(2.0) if half_width is None else half_width
    xs = ys = np.linspace(-half_width, half_width, n)
    pts = np.stack([*np.meshgrid(xs, ys, indexing="xy"), np.full((n, n), z)], -1)
    q = model.ik(p, pts)
    m = model.mass_matrix(p, q, pts)
    diag = np.diagonal(m, axis1=-2, axis2=-1)
    off = np.abs(m - np.einsum("...i,ij->...ij", diag, np.eye(3)))
    ratio = np.max(off, axis=-1) / diag
    ok = np.all(np.isfinite(diag), axis=-1)
    if not ok.any():
        raise ValueError(f"no reachable point on the cut z = {z!r} m")
    return MassMatrixCut(xs, ys, float(z), m, float(np.max(diag[ok]) / np.min(diag[ok])),
                         float(np.max(ratio[ok])), float(np.mean(ratio[ok])))


def thesis_sim(robot: RobotParams, duration: float = 2.4, speed: float | None = None,
               dt: float = 1e-3):
    """The thesis's experiment on this robot: a conveyor crossing the usable
    disc through its centre (direction (0.95, 0.31, 0) in {R}) at ``speed`` m/s
    (default: 0.6 of the disc radius per run), a stereo camera 0.5 l_b above it."""
    if not (np.isfinite(duration) and duration > 0.0):
        raise ValueError(f"duration = {duration!r} s: must be finite and > 0")
    z, radius = usable_disc(generated_model(CONTROLLER_MODEL), robot.as_tuple())
    speed = 0.6 * radius / duration if speed is None else speed
    if not (np.isfinite(speed) and speed > 0.0):
        raise ValueError(f"conveyor speed = {speed!r} m/s: must be finite and > 0")
    direction = np.array([0.95, 0.31, 0.0]) / np.hypot(0.95, 0.31)
    start = np.array([0.0, 0.0, z]) - direction * speed * duration / 2
    cam = StereoCamera(focal=800.0, baseline=0.1 * robot.l_b, centre=(0.0, 0.0, z + 0.5 * robot.l_b))
    return TaskSim(robot, conveyor(start, speed * direction), cam, duration=duration, dt=dt)
