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
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import ModuleType

import numpy as np

from ._checks import check_positive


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
    """

    dt: float = 1e-3
    substeps: int = 2
    motor_lag: float = 2e-3
    tau_max: float = np.inf
    encoder_counts: int = 2 ** 20
    noise_std: float = 0.0
    seed: int = 20261213
    common_noise: bool = False

    def __post_init__(self) -> None:
        check_positive(self, "dt", unit="s")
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


@dataclass
class Plant:
    """B simulated robots of model ``model`` with parameters ``p`` (12 floats or
    12 arrays of shape (B,)).  State q, qd, tau: (B, 3) in rad, rad/s, N m."""

    model: ModuleType
    p: tuple
    config: PlantConfig
    q: np.ndarray
    qd: np.ndarray
    tau: np.ndarray = field(init=False)
    rng: np.random.Generator = field(init=False)
    _prev_meas: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.q = np.array(self.q, dtype=float, ndmin=2)
        self.qd = np.array(np.broadcast_to(self.qd, self.q.shape), dtype=float)
        if self.q.shape[-1] != 3:
            raise ValueError(f"Plant.q must have shape (B, 3), got {self.q.shape}")
        self.tau = np.zeros_like(self.q)
        self.rng = np.random.default_rng(self.config.seed)
        self._prev_meas = self._quantise(self.q)

    def hold_torque(self) -> np.ndarray:
        """Set the motor torque to the gravity torque at the current state and return it
        (a start at rest, with the current already settled)."""
        x = self.model.fk(self.p, self.q)
        self.tau = np.asarray(self.model.gravity(self.p, self.q, x), dtype=float)
        return self.tau

    def _quantise(self, q: np.ndarray) -> np.ndarray:
        n = self.config.encoder_counts
        if n == 0:
            return q.copy()
        res = 2.0 * np.pi / n
        return np.round(q / res) * res

    def measure(self) -> tuple[np.ndarray, np.ndarray]:
        """(q_meas, qd_meas), each (B, 3): quantised q plus noise, and the backward
        difference of two successive measurements over dt."""
        q_meas = self._quantise(self.q)
        if self.config.noise_std > 0.0:
            shape = q_meas.shape[-1:] if self.config.common_noise else q_meas.shape
            q_meas = q_meas + self.rng.normal(0.0, self.config.noise_std, size=shape)
        qd_meas = (q_meas - self._prev_meas) / self.config.dt
        self._prev_meas = q_meas
        return q_meas, qd_meas

    def saturate(self, tau_cmd: np.ndarray) -> np.ndarray:
        """The command clipped to +-tau_max per motor (N m)."""
        return np.clip(tau_cmd, -self.config.tau_max, self.config.tau_max)

    def _deriv(self, q, qd, tau, tau_cmd):
        qdd = self.model.forward_dynamics(self.p, q, qd, tau)
        if self.config.motor_lag > 0.0:
            dtau = (tau_cmd - tau) / self.config.motor_lag
        else:
            dtau = np.zeros_like(tau)
        return qd, qdd, dtau

    def step(self, tau_cmd: np.ndarray) -> None:
        """Advance one control period dt with tau_cmd (B, 3) held; raises
        DivergedError when a robot leaves its assembly (NaN dynamics)."""
        cmd = self.saturate(np.asarray(tau_cmd, dtype=float))
        if self.config.motor_lag == 0.0:
            self.tau = cmd
        h = self.config.dt / self.config.substeps
        y = (self.q, self.qd, self.tau)
        for _ in range(self.config.substeps):
            k1 = self._deriv(*y, cmd)
            k2 = self._deriv(*(a + 0.5 * h * b for a, b in zip(y, k1)), cmd)
            k3 = self._deriv(*(a + 0.5 * h * b for a, b in zip(y, k2)), cmd)
            k4 = self._deriv(*(a + h * b for a, b in zip(y, k3)), cmd)
            y = tuple(a + h / 6.0 * (b1 + 2 * b2 + 2 * b3 + b4)
                      for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4))
        bad = ~np.all(np.isfinite(np.concatenate(y, axis=-1)), axis=-1)
        if bad.any():
            rows = tuple(int(b) for b in np.flatnonzero(bad))
            raise DivergedError(f"plant state became NaN in row(s) {rows}: a robot left "
                                "its workspace or met a singularity", rows)
        self.q, self.qd, self.tau = (np.asarray(a, dtype=float) for a in y)
