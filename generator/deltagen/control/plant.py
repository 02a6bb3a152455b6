"""Closed-loop plant: forward dynamics of a model module, sampled control.

Every quantity carries a leading batch axis B: one call advances B
independent robots (different controllers, or a sweep), because the emitted
kernels broadcast over leading axes, parameters included.

Continuous part, integrated by fixed-step RK4 between two control ticks with
the command held (zero-order hold):

    q-dot   = qd
    qd-dot  = forward_dynamics(p, q, qd, tau)        (the plant's own model)
    tau-dot = (sat(tau_cmd) - tau) / T_m              (motor current rise,
                                                       Codourey's T_m = 2 ms)

The measurement is q quantised to the encoder resolution 2 pi / counts, plus
seeded Gaussian noise; the velocity the controller sees is the backward
difference of two successive measurements.  With ``common_noise`` every batch
row gets the same noise draws (common random numbers), so the run of one row
does not depend on how many rows run beside it, nor on which.

Three effects of a built robot, each off by default (then the plant is the
one above, operation for operation):

* ``friction`` (control/friction.py): tau_f(v) opposes the joint velocity,
  qd-dot = forward_dynamics(p, q, qd, tau - tau_f(qd)).
* ``gearbox`` (deltagen.description.limits.GearboxCompliance): a two-mass drive per joint.
  The motor side (rotor and gear, inertia J_m = i_motor, angle theta) drives
  the arm through a spring-damper; the arm side is the model with i_motor = 0:

      tau_s        = k (theta - q) + d (theta-dot - qd)
      qd-dot       = forward_dynamics(p with i_motor = 0, q, qd, tau_s)
      theta-ddot   = (tau - tau_s - tau_f(theta-dot)) / J_m

  (with k -> inf this is the rigid plant; one joint alone oscillates at
  sqrt(k (1/J_m + 1/J_l))).  The encoder then reads theta (on the motor, as on
  most robots) unless ``PlantConfig.encoder`` is "link".
* ``delay``: the command passed to ``step`` at tick k is applied during the
  period after tick k + delay (a controller that needs a full period to
  compute); until then the torque held at the start is applied.

The energy dissipated by friction and by the gearbox damping is integrated with
the state (``friction_energy``, ``damping_energy``, J per row), for energy
balances.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from types import ModuleType

import numpy as np

from ..description.limits import GearboxCompliance
from ._checks import check_positive
from .friction import FrictionConfig

#: Largest h * rate (RK4 step times the fastest eigenvalue's magnitude) the plant
#: accepts for friction and gearbox: RK4 is stable to 2.78 on the real axis and
#: 2.83 on the imaginary one.
MAX_STEP_RATE = 2.0


class DivergedError(FloatingPointError):
    """The plant state became non-finite; ``rows``: the batch rows that did."""

    def __init__(self, message: str, rows: tuple[int, ...]):
        super().__init__(message)
        self.rows = rows


@dataclass(frozen=True)
class PlantConfig:
    """Simulation settings (SI units).

    dt: control period (s), 1 kHz by default.  substeps: RK4 steps per period.
    motor_lag: time constant T_m of the torque rise (s); 0 applies the
      command instantly.  tau_max: torque saturation per motor (N m, inf: none).
    encoder_counts: counts per joint revolution (0: no quantisation).
    noise_std: standard deviation of the position noise (rad).
    seed: seed of the noise generator.
    common_noise: every batch row gets the same noise draws (otherwise each row
      its own, drawn jointly, so that row b's noise depends on the batch size).
    friction: joint friction (all zero: none).
    gearbox: compliance of the two-mass drive (None: rigid).  encoder: what the
      encoder reads with a gearbox, "motor" (theta) or "link" (q).
    delay: control periods between a command and its application (integer >= 0).
    """

    dt: float = 1e-3
    substeps: int = 2
    motor_lag: float = 2e-3
    tau_max: float = np.inf
    encoder_counts: int = 2 ** 20
    noise_std: float = 0.0
    seed: int = 20261213
    common_noise: bool = False
    friction: FrictionConfig = FrictionConfig()
    gearbox: GearboxCompliance | None = None
    encoder: str = "motor"
    delay: int = 0

    def __post_init__(self) -> None:
        check_positive(self, "dt", unit="s")
        if not isinstance(self.friction, FrictionConfig):
            raise ValueError(f"PlantConfig.friction = {self.friction!r}: must be a "
                             "FrictionConfig")
        if self.gearbox is not None and not isinstance(self.gearbox, GearboxCompliance):
            raise ValueError(f"PlantConfig.gearbox = {self.gearbox!r}: must be None or a "
                             "GearboxCompliance")
        if self.encoder not in ("motor", "link"):
            raise ValueError(f"PlantConfig.encoder = {self.encoder!r}: must be 'motor' or "
                             "'link'")
        if isinstance(self.delay, bool) or int(self.delay) != self.delay or self.delay < 0:
            raise ValueError(f"PlantConfig.delay = {self.delay!r}: must be an integer >= 0 "
                             "(control periods)")
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ValueError(f"PlantConfig.substeps = {self.substeps!r}: must be an integer >= 1")
        if not (np.isfinite(self.motor_lag) and self.motor_lag >= 0.0):
            raise ValueError(f"PlantConfig.motor_lag = {self.motor_lag!r} s: must be >= 0")
        if self.motor_lag > 0.0 and self.dt / self.substeps > 2.5 * self.motor_lag:
            raise ValueError(f"PlantConfig.substeps = {self.substeps!r}: RK4 step "
                             f"{self.dt / self.substeps!r} s too long for motor_lag "
                             f"{self.motor_lag!r} s (need step <= 2.5 motor_lag)")
        if not self.tau_max > 0.0:
            raise ValueError(f"PlantConfig.tau_max = {self.tau_max!r} N m: must be > 0")
        if int(self.encoder_counts) != self.encoder_counts or self.encoder_counts < 0:
            raise ValueError(
                f"PlantConfig.encoder_counts = {self.encoder_counts!r}: must be an integer >= 0")
        if not (np.isfinite(self.noise_std) and self.noise_std >= 0.0):
            raise ValueError(f"PlantConfig.noise_std = {self.noise_std!r} rad: must be >= 0")
        if int(self.seed) != self.seed or self.seed < 0:
            raise ValueError(f"PlantConfig.seed = {self.seed!r}: must be an integer >= 0")


def batch_params(params: list) -> tuple:
    """Twelve arrays of shape (B,) from B parameter tuples: the ``p`` of a batch."""
    arr = np.asarray([tuple(map(float, p)) for p in params], dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 12:
        raise ValueError(f"parameter tuples must have 12 entries, got shape {arr.shape}")
    return tuple(arr[:, k] for k in range(12))


def link_params(p) -> tuple:
    """The parameters of the arm side of the two-mass drive: ``p`` with i_motor = 0."""
    out = list(p)
    out[9] = np.zeros_like(np.asarray(p[9], dtype=float))
    return tuple(out)


@dataclass
class Plant:
    """B simulated robots of model ``model`` with parameters ``p`` (12 floats or
    12 arrays of shape (B,)).  State q, qd, tau: (B, 3) in rad, rad/s, N m; with
    a gearbox also theta, theta_d (B, 3), the motor side (rad, rad/s)."""

    model: ModuleType
    p: tuple
    config: PlantConfig
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray = field(init=False)
    theta: np.ndarray = field(init=False)
    theta_d: np.ndarray = field(init=False)
    friction_energy: np.ndarray = field(init=False)
    damping_energy: np.ndarray = field(init=False)
    rng: np.random.Generator = field(init=False)
    _prev_meas: np.ndarray = field(init=False)
    _pending: deque = field(init=False)

    def __post_init__(self) -> None:
        self.q = np.array(self.q, dtype=float, ndmin=2)
        self.qd = np.array(np.broadcast_to(self.qd, self.q.shape), dtype=float)
        if self.q.shape[-1] != 3:
            raise ValueError(f"Plant.q must have shape (B, 3), got {self.q.shape}")
        self.tau = np.zeros_like(self.q)
        self.theta, self.theta_d = self.q.copy(), self.qd.copy()
        self.friction_energy = np.zeros(self.q.shape[:-1])
        self.damping_energy = np.zeros(self.q.shape[:-1])
        self.rng = np.random.default_rng(self.config.seed)
        self._pending = deque()
        self._check_step_rate()
        self._prev_meas = self._quantise(self._encoder_angle())

    @property
    def compliant(self) -> bool:
        """True with a two-mass drive (``PlantConfig.gearbox``)."""
        return self.config.gearbox is not None

    def _motor_inertia(self) -> np.ndarray:
        """J_m = i_motor (kg m^2), shape (B, 1) or (1,)."""
        return np.atleast_1d(np.asarray(self.p[9], dtype=float))[..., None]

    def _check_step_rate(self) -> None:
        """Refuse an RK4 step that friction's slope or the gearbox would make
        unstable: h * rate <= MAX_STEP_RATE with the smallest inertia at the start."""
        cfg, h = self.config, self.config.dt / self.config.substeps
        if not (cfg.friction.active or self.compliant):
            return
        m = self.model.mass_matrix(self.p, self.q, self.model.fk(self.p, self.q))
        j_min = float(np.min(np.linalg.eigvalsh(m)))
        if self.compliant:
            j_m = float(np.min(self._motor_inertia()))
            if not j_m > 0.0:
                raise ValueError("PlantConfig.gearbox: the two-mass drive needs i_motor > 0 "
                                 f"(the motor side's inertia), got i_motor = {j_m!r} kg m^2")
            p_l = link_params(self.p)
            m_l = self.model.mass_matrix(p_l, self.q, self.model.fk(p_l, self.q))
            inv = 1.0 / j_m + 1.0 / float(np.min(np.linalg.eigvalsh(m_l)))
            k, d = max(cfg.gearbox.stiffness), max(cfg.gearbox.damping)
            rate = max(np.sqrt(k * inv), d * inv)
            if h * rate > MAX_STEP_RATE:
                raise ValueError(f"PlantConfig.substeps = {cfg.substeps!r}: RK4 step {h!r} s "
                                 f"too long for the gearbox (stiffness {k!r} N m/rad, damping "
                                 f"{d!r} N m s/rad: rate {rate:.4g} 1/s), need substeps >= "
                                 f"{int(np.ceil(cfg.dt * rate / MAX_STEP_RATE))}")
            j_min = j_m
        rate = cfg.friction.slope / j_min
        if h * rate > MAX_STEP_RATE:
            raise ValueError(f"PlantConfig.friction.smoothing = {cfg.friction.smoothing!r} rad/s: "
                             f"friction slope {cfg.friction.slope:.4g} N m s/rad on inertia "
                             f"{j_min:.4g} kg m^2 too steep for the RK4 step {h!r} s; raise "
                             "smoothing or substeps")

    def _encoder_angle(self) -> np.ndarray:
        return self.theta if self.compliant and self.config.encoder == "motor" else self.q

    def hold_torque(self) -> np.ndarray:
        """Set the motor torque to the gravity torque at the current state and return it
        (a start at rest, with the current already settled; with a gearbox the
        spring is deflected to carry it, theta = q + g / k)."""
        x = self.model.fk(self.p, self.q)
        self.tau = np.asarray(self.model.gravity(self.p, self.q, x), dtype=float)
        if self.compliant:
            self.theta = self.q + self.tau / np.asarray(self.config.gearbox.stiffness)
            self.theta_d = self.qd.copy()
            self._prev_meas = self._quantise(self._encoder_angle())
        return self.tau

    def _quantise(self, q: np.ndarray) -> np.ndarray:
        n = self.config.encoder_counts
        if n == 0:
            return q.copy()
        res = 2.0 * np.pi / n
        return np.round(q / res) * res

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        """(q_meas, qd_meas), each (B, 3): the encoder angle (q, or theta with a
        gearbox and encoder "motor") quantised plus noise, and the backward
        difference of two successive measurements over dt."""
        q_meas = self._quantise(self._encoder_angle())
        if self.config.noise_std > 0.0:
            shape = q_meas.shape[-1:] if self.config.common_noise else q_meas.shape
            q_meas = q_meas + self.rng.normal(0.0, self.config.noise_std, size=shape)
        qd_meas = (q_meas - self._prev_meas) / self.config.dt
        self._prev_meas = q_meas
        return q_meas, qd_meas

    def saturate(self, tau_cmd: np.ndarray) -> np.ndarray:
        """The command clipped to +-tau_max per motor (N m)."""
        return np.clip(tau_cmd, -self.config.tau_max, self.config.tau_max)

    def _lag(self, tau, tau_cmd):
        if self.config.motor_lag > 0.0:
            return (tau_cmd - tau) / self.config.motor_lag
        return np.zeros_like(tau)

    def _deriv(self, q, qd, tau, tau_cmd):
        """The rigid plant without friction: today's equations, nothing added."""
        qdd = self.model.forward_dynamics(self.p, q, qd, tau)
        return qd, qdd, self._lag(tau, tau_cmd)

    def _deriv_full(self, y, tau_cmd):
        """Derivative of (q, qd, tau, theta, theta_d, friction energy, damping energy)."""
        q, qd, tau, th, thd, _, _ = y
        fr, gb = self.config.friction, self.config.gearbox
        dtau = self._lag(tau, tau_cmd)
        if gb is None:
            tf = fr.torque(qd) if fr.active else np.zeros_like(qd)
            qdd = self.model.forward_dynamics(self.p, q, qd, tau - tf)
            return (qd, qdd, dtau, thd, np.zeros_like(thd), np.sum(tf * qd, axis=-1),
                    np.zeros(q.shape[:-1]))
        k, d = np.asarray(gb.stiffness), np.asarray(gb.damping)
        spring = k * (th - q) + d * (thd - qd)
        tf = fr.torque(thd) if fr.active else np.zeros_like(thd)
        qdd = self.model.forward_dynamics(link_params(self.p), q, qd, spring)
        thdd = (tau - spring - tf) / self._motor_inertia()
        return (qd, qdd, dtau, thd, thdd, np.sum(tf * thd, axis=-1),
                np.sum(d * (thd - qd) ** 2, axis=-1))

    def _applied(self, tau_cmd: np.ndarray) -> np.ndarray:
        """The command applied this period: ``tau_cmd`` without delay, else the one
        passed ``delay`` calls ago (the torque held at the first call before)."""
        cmd = self.saturate(np.asarray(tau_cmd, dtype=float))
        n = self.config.delay
        if n == 0:
            return cmd
        if not self._pending:
            self._pending.extend(np.array(np.broadcast_to(self.tau, cmd.shape)) for _ in range(n))
        self._pending.append(cmd)
        return self._pending.popleft()

    def step(self, tau_cmd: np.ndarray) -> None:
        """Advance one control period dt with tau_cmd (B, 3) held (applied after
        ``delay`` periods); raises DivergedError when a robot leaves its assembly
        (NaN dynamics)."""
        cmd = self._applied(tau_cmd)
        if self.config.motor_lag == 0.0:
            self.tau = cmd
        full = self.config.friction.active or self.compliant
        if full:
            y = (self.q, self.qd, self.tau, self.theta, self.theta_d, self.friction_energy,
                 self.damping_energy)
            y = self._rk4(y, lambda *a: self._deriv_full(a, cmd))
        else:
            y = self._rk4((self.q, self.qd, self.tau), lambda *a: self._deriv(*a, cmd))
        bad = ~np.all(np.isfinite(np.concatenate(y[:3], axis=-1)), axis=-1)
        if bad.any():
            rows = tuple(int(b) for b in np.flatnonzero(bad))
            raise DivergedError(f"plant state became NaN in row(s) {rows}: a robot left "
                                "its workspace or met a singularity", rows)
        self.q, self.qd, self.tau = (np.asarray(a, dtype=float) for a in y[:3])
        if full:
            self.theta, self.theta_d, self.friction_energy, self.damping_energy = (
                np.asarray(a, dtype=float) for a in y[3:])
        if not self.compliant:
            self.theta, self.theta_d = self.q, self.qd

    def _rk4(self, y: tuple, f) -> tuple:
        """``substeps`` classical RK4 steps of y' = f(*y) over dt."""
        h = self.config.dt / self.config.substeps
        for _ in range(self.config.substeps):
            k1 = f(*y)
            k2 = f(*(a + 0.5 * h * b for a, b in zip(y, k1)))
            k3 = f(*(a + 0.5 * h * b for a, b in zip(y, k2)))
            k4 = f(*(a + h * b for a, b in zip(y, k3)))
            y = tuple(a + h / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4)
                      for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4))
        return y
