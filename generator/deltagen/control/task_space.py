"""The thesis's task-function controllers (Rodriguez 2012, chapter 3).

The robot is velocity controlled: a fast inner loop makes theta-dot = u
(section 3.1), so the plant is kinematic, theta_{k+1} = theta_k + dt u_k
with u held over the period (optionally behind a first-order velocity lag).
Four laws, each with the estimates the thesis allows (hats):

    p-cart    (3.8, 3.9):  u = J^_theta(x) [xd^_d + K_p e^_x]
    pi-cart   (3.27):      u = J^_theta(x) [xd^_d + K_i sigma^_x + K_p e^_x]
    p-sensor  (3.15, 3.16): u = J^_theta(x) J^_s^-1(x) [sd^_d + K_p e^_s]
    pi-sensor (3.29):      u = J^_theta(x) J^_s^-1(x) [sd^_d + K_i sigma^_s + K_p e^_s]

with e_x = x_d - x (3.5), e_s = s_d - s (3.13), sigma-dot = e (3.20) and the
error model of the thesis: x^ = D_c x + c_x, x^_d = D_c x_d + c_x (so
e^_x = D_c e_x, 3.11, and xd^_d = D_c xd_d, 3.12), likewise s^ = D_c s + c_s.
J^_theta comes from the lumped kernels with the estimated parameters p^,
J^_s from the estimated camera; both are evaluated at x^ = fk(p^, theta).

Mapping of the thesis's conventions to ours (docs/model.md):
L = r_a, l = r_b, b = l_a, a = l_b; theta_i = -q_i (the thesis measures the
arm angle upwards); its frame is ours rotated about z by beta0,
x_th = Rz(beta0) x, so its beta_i = phi_i + beta0.  Its chapter-1 figures
put arm 1 at -30 degrees, hence beta0 = -pi/6 by default.  Then
J_theta(x) = d theta / d x_th = -J^-1 Rz(beta0)^T and
J_x(theta) = d x_th / d theta = -Rz(beta0) J.  D_c, c_x and alpha are given
in the thesis frame; every error this module reports is in that frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import ModuleType

import numpy as np

from ._checks import check_positive
from ..description.params import RobotParams
from ..checking.runtime import generated_model
from .camera import StereoCamera
from .plant import batch_params
from .trajectories import CartesianTrajectory

LAWS = ("p-cart", "pi-cart", "p-sensor", "pi-sensor")
THESIS_BETA0 = -np.pi / 6


@dataclass(frozen=True)
class ThesisFrame:
    """The thesis's frame: ours rotated about z by beta0 (rad)."""

    beta0: float = THESIS_BETA0

    @property
    def rot(self) -> np.ndarray:
        """Rz(beta0), (3, 3): x_th = rot @ x."""
        c, s = np.cos(self.beta0), np.sin(self.beta0)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def to_thesis(self, v) -> np.ndarray:
        """A vector of {R} (..., 3) in the thesis frame."""
        return np.asarray(v, float) @ self.rot.T

    def from_thesis(self, v) -> np.ndarray:
        """A vector of the thesis frame (..., 3) in {R}."""
        return np.asarray(v, float) @ self.rot

    def j_theta(self, model: ModuleType, p, q, x) -> np.ndarray:
        """The thesis's J_theta(x) = d theta / d x_th = -J^-1 Rz^T, (..., 3, 3) rad/m."""
        return -model.jacobian_inverse(p, q, x) @ self.rot.T

    def j_x(self, model: ModuleType, p, q, x) -> np.ndarray:
        """The thesis's J_x(theta) = d x_th / d theta = -Rz J, (..., 3, 3) m/rad."""
        return -self.rot @ model.jacobian(p, q, x)


@dataclass(frozen=True)
class TaskGains:
    """Diagonal gains: kp (1/s) and ki (1/s^2), one per task coordinate."""

    kp: tuple[float, float, float] = (8.0, 8.0, 8.0)
    ki: tuple[float, float, float] = (16.0, 16.0, 16.0)

    def __post_init__(self) -> None:
        for name in ("kp", "ki"):
            v = np.asarray(getattr(self, name), float)
            if v.shape != (3,) or not np.all(np.isfinite(v)) or np.any(v < 0):
                raise ValueError(f"TaskGains.{name} = {getattr(self, name)!r}: "
                                 "must be three finite numbers >= 0")


@dataclass(frozen=True)
class Estimates:
    """What the controller believes.  d_c: diagonal of D_c; c: offset c_x (m,
    thesis frame) or c_s (px); robot: p^ (None: the true robot); camera: the
    camera model of J^_s (None: the true camera)."""

    d_c: tuple[float, float, float] = (1.0, 1.0, 1.0)
    c: tuple[float, float, float] = (0.0, 0.0, 0.0)
    robot: RobotParams | None = None
    camera: StereoCamera | None = None


@dataclass(frozen=True)
class TaskCase:
    """One controller with its estimates; label names it in tables."""

    law: str
    gains: TaskGains = TaskGains()
    est: Estimates = Estimates()
    label: str = ""

    def __post_init__(self) -> None:
        if self.law not in LAWS:
            raise ValueError(f"TaskCase.law = {self.law!r}: must be one of {', '.join(LAWS)}")


@dataclass(frozen=True)
class TaskSim:
    """The experiment: true robot and camera, the target (a conveyor), run length
    (s), control period (s), start offset of the plate from the target (m,
    {R}), inner velocity-loop time constant (s, 0: ideal theta-dot = u),
    divergence limit on |e_x| (m)."""

    robot: RobotParams
    target: CartesianTrajectory
    camera: StereoCamera
    duration: float = 2.0
    dt: float = 1e-3
    start_offset: tuple[float, float, float] = (0.02, -0.015, 0.01)
    velocity_lag: float = 0.0
    frame: ThesisFrame = ThesisFrame()
    diverged_at: float = 0.3

    def __post_init__(self) -> None:
        check_positive(self, "duration", "dt", unit="s")
        if not self.velocity_lag >= 0.0:
            raise ValueError(f"TaskSim.velocity_lag = {self.velocity_lag!r} s: must be >= 0")


@dataclass
class TaskResult:
    """t (N,); e (B, N, 3): e_x (m, thesis frame) for Cartesian laws, e_s (px)
    for sensor laws, NaN after divergence; q, x (B, N, 3) joint and plate
    ({R}); alive (B,): False where the run diverged."""

    sim: TaskSim
    cases: list[TaskCase]
    t: np.ndarray
    e: np.ndarray
    q: np.ndarray
    x: np.ndarray
    alive: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))


class _Batch:
    """Per-row constants of a batch of cases, as arrays."""

    def __init__(self, sim: TaskSim, cases: list[TaskCase]):
        self.sensor = np.array([c.law.endswith("sensor") for c in cases])
        self.integral = np.array([c.law.startswith("pi") for c in cases])
        self.kp = np.array([c.gains.kp for c in cases], float)
        self.ki = np.where(self.integral[:, None], np.array([c.gains.ki for c in cases], float), 0.0)
        self.d = np.array([c.est.d_c for c in cases], float)
        self.c = np.array([c.est.c for c in cases], float)
        self.p_hat = batch_params([(c.est.robot or sim.robot).as_tuple() for c in cases])
        self.cams = [c.est.camera or sim.camera for c in cases]


def sensor_jacobian_thesis(cam: StereoCamera, frame: ThesisFrame, x) -> np.ndarray:
    """J_s in the thesis frame, ds/dx_th = J_s Rz^T, (..., 3, 3) px/m."""
    return cam.jacobian(x) @ frame.rot.T


def _command(sim: TaskSim, bt: _Batch, model, q, x, xd, vd, sig):
    """u = theta-dot (B, 3) of every row and the estimated errors e^ (B, 3)."""
    fr = sim.frame
    x_enc = model.fk(bt.p_hat, q)                          # x^ of J^_theta
    j_theta = fr.j_theta(model, bt.p_hat, q, x_enc)        # (B, 3, 3)
    e_hat = bt.d * (fr.to_thesis(xd) - fr.to_thesis(x))    # D_c e_x (c_x cancels)
    v_hat = bt.d * fr.to_thesis(vd)
    s, s_d = sim.camera.signals(x), sim.camera.signals(np.broadcast_to(xd, x.shape))
    s_hat, s_d_hat = bt.d * s + bt.c, bt.d * s_d + bt.c
    sd_dot = np.einsum("ij,j->i", sim.camera.jacobian(xd), vd)
    es_hat, vs_hat = s_d_hat - s_hat, bt.d * sd_dot
    err = np.where(bt.sensor[:, None], es_hat, e_hat)
    w = np.where(bt.sensor[:, None], vs_hat, v_hat) + bt.kp * err + bt.ki * sig
    for b in np.flatnonzero(bt.sensor):
        js = sensor_jacobian_thesis(bt.cams[b], fr, x_enc[b])
        w[b] = np.linalg.solve(js, w[b])
    return np.einsum("bij,bj->bi", j_theta, w), err


def simulate(sim: TaskSim, cases: list[TaskCase], model: ModuleType | None = None) -> TaskResult:
    """Run every case side by side on the conveyor target; see the module docstring."""
    model = model or generated_model("delta_model")
    bt, p = _Batch(sim, cases), sim.robot.as_tuple()
    n, nb = int(round(sim.duration / sim.dt)), len(cases)
    t = np.arange(n + 1) * sim.dt
    xd_all, vd_all, _ = sim.target.evaluate(t)
    q = np.repeat(model.ik(p, xd_all[0] + np.asarray(sim.start_offset))[None], nb, 0)
    if not np.all(np.isfinite(q)):
        raise ValueError("the start position (target + start_offset) is unreachable")
    qdot, sig = np.zeros((nb, 3)), np.zeros((nb, 3))
    alive = np.ones(nb, bool)
    logs = {k: np.full((nb, n + 1, 3), np.nan) for k in ("e", "q", "x")}
    for k in range(n + 1):
        x = model.fk(p, q)
        e_true = np.where(bt.sensor[:, None],
                          sim.camera.signals(np.broadcast_to(xd_all[k], x.shape))
                          - sim.camera.signals(x),
                          sim.frame.to_thesis(xd_all[k] - x))
        logs["e"][alive, k], logs["q"][alive, k], logs["x"][alive, k] = (
            e_true[alive], q[alive], x[alive])
        if k == n:
            break
        u, err = _command(sim, bt, model, q, x, xd_all[k], vd_all[k], sig)
        cmd = -u                                           # q-dot = -theta-dot
        if sim.velocity_lag > 0.0:
            a = np.exp(-sim.dt / sim.velocity_lag)
            qdot = cmd + (qdot - cmd) * a
        else:
            qdot = cmd
        q_new, sig_new = q + sim.dt * qdot, sig + sim.dt * err
        x_new = model.fk(p, q_new)
        ok = np.all(np.isfinite(x_new), -1) & (
            np.linalg.norm(x_new - xd_all[k + 1], axis=-1) < sim.diverged_at)
        alive &= ok
        q = np.where(alive[:, None], q_new, q)
        sig = np.where(alive[:, None], sig_new, sig)
    return TaskResult(sim, list(cases), t, logs["e"], logs["q"], logs["x"], alive)
