"""Codourey's joint-space controllers (Codourey 1996, section 5, Fig. 5 and 6).

Each control tick, from the measured q_m, qd_m and the reference
(q_d, qd_d, qdd_d, X_d, Xdd_d) of the controller's model (``delta_model``,
Codourey's lumped masses, parameters p_c):

    a_fb  = K_p (q_d - q_m) + K_d (e_k - e_{k-1}) / dt      PD, in rad/s^2
    tau_fb = M(q_m) a_fb           with mass-matrix decoupling (Fig. 5, eq. 34)
           = diag(I_c) a_fb        without (constant diagonal inertia I_c)
    tau    = tau_fb + tau_ff

and the four feedforwards of Fig. 6:

1. ``pd``:           tau_ff = 0 (optionally + gravity g(q_d))
2. ``ff-const``:     tau_ff = diag(I_c) qdd_d(t) (optionally + g(q_d))
3. ``ff-dyn``:       tau_ff = eq. 24 at t:
                     I_b qdd_d + m_nt J^T (Xdd_d + g e_z) - m_b r_Gb g cos q_d
4. ``ff-dyn-shift``: eq. 24 evaluated on the reference at t + T_m, the
                     "phase shift" that absorbs the current rise time T_m.

Optionally each feedforward also carries the controller's friction model,
tau_ff += tau_f^(qd_d) (control/friction.py, on the reference velocity of the
same instant as the rest of its feedforward; e.g. identified coefficients).
With a gearbox stiffness k (``gear_stiffness``) the PD's position reference
for the motor side is advanced by the deflection the arm's feedforward torque
needs, q_d + (tau_ff - i_motor qdd_d) / k (the spring carries the arm's torque,
the rotor's own inertia acts before it), its velocity by the deflection's
backward difference.

The derivative acts on the backward difference of the error e = q_d - q_m,
as a sampled PD does: the measured velocity (q_m,k - q_m,k-1) / dt lags the
true one by dt/2, and comparing it with the exact q-dot_d(t_k) would feed
K_d (dt/2) q-ddot_d back as a spurious error (0.9 mrad RMS on the RL5 cycle
with a perfect model).  Gains are in acceleration units (K_p = omega^2, K_d = 2 zeta omega) so that
with decoupling every axis is the same second-order loop.  Torques in N m.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import numpy as np

from ._checks import check_positive
from .friction import FrictionConfig
from .trajectories import JointReference

KINDS = ("pd", "ff-const", "ff-dyn", "ff-dyn-shift")


@dataclass(frozen=True)
class PDGains:
    """Bandwidth omega (rad/s) and damping ratio zeta of the PD loop."""

    omega: float = 40.0
    zeta: float = 1.0

    def __post_init__(self) -> None:
        check_positive(self, "omega", unit="rad/s")
        check_positive(self, "zeta")

    @property
    def kp(self) -> float:
        """K_p = omega^2 (1/s^2)."""
        return self.omega ** 2

    @property
    def kd(self) -> float:
        """K_d = 2 zeta omega (1/s)."""
        return 2.0 * self.zeta * self.omega


@dataclass(frozen=True)
class CodoureyConfig:
    """One controller of Fig. 6.

    kind: one of KINDS.  decouple: multiply the PD output by M(q_m) (Fig. 5).
    gravity: add g(q_d) to ``pd`` and ``ff-const`` (eq. 24 contains it already).
    phase_shift: advance of the feedforward of ``ff-dyn-shift`` (s, Codourey T_m).
    friction: the friction the feedforward compensates (all zero: none).
    gear_stiffness: gearbox stiffness the reference compensates (N m/rad, one
    number or one per joint; inf: none; only with a feedforward, not for ``pd``).
    """

    kind: str = "ff-dyn-shift"
    gains: PDGains = PDGains()
    decouple: bool = True
    gravity: bool = False
    phase_shift: float = 2e-3
    friction: FrictionConfig = FrictionConfig()
    gear_stiffness: float | tuple[float, float, float] = float("inf")

    def __post_init__(self) -> None:
        gs = np.asarray(self.gear_stiffness, dtype=float)
        if gs.shape not in ((), (3,)) or not np.all(gs > 0.0):
            raise ValueError(f"CodoureyConfig.gear_stiffness = {self.gear_stiffness!r} N m/rad: "
                             "one number or three, each > 0 (inf: no compensation)")
        if self.kind == "pd" and np.isfinite(gs).any():
            raise ValueError("CodoureyConfig.gear_stiffness: pd has no feedforward torque to "
                             "deflect the gearbox by")
        if self.kind not in KINDS:
            raise ValueError(f"CodoureyConfig.kind = {self.kind!r}: must be one of {', '.join(KINDS)}")
        if not (np.isfinite(self.phase_shift) and self.phase_shift >= 0.0):
            raise ValueError(f"CodoureyConfig.phase_shift = {self.phase_shift!r} s: must be >= 0")


def lumped_masses(p) -> dict[str, np.ndarray]:
    """Codourey's lumped quantities from the twelve parameters (docs/model.md):
    m_nt = m_plate + m_payload + 3 (1 - r) m_forearm (kg),
    m_b = m_arm + m_elbow + r m_forearm (kg),
    m_b r_Gb = l_a (m_arm / 2 + m_elbow + r m_forearm) (kg m, eq. 16),
    I_b = i_motor + l_a^2 (m_arm / 3 + m_elbow + r m_forearm) (kg m^2, eq. 17-18)."""
    r_a, r_b, l_a, l_b, m_pl, m_pay, m_fa, m_arm, m_el, i_m, r, g = (
        np.asarray(v, dtype=float) for v in p)
    return {
        "m_nt": m_pl + m_pay + 3.0 * (1.0 - r) * m_fa,
        "mb_rgb": l_a * (m_arm / 2.0 + m_el + r * m_fa),
        "I_b": i_m + l_a ** 2 * (m_arm / 3.0 + m_el + r * m_fa),
        "g": g,
    }


def feedforward_eq24(model: ModuleType, p, q, x, xdd, qdd) -> np.ndarray:
    """Codourey eq. 24: Gamma = I_b qdd + J^T m_nt Xdd - J^T G_n - Gamma_Gb with
    G_n = m_nt (0, 0, -g) (eq. 19) and Gamma_Gb = m_b r_Gb g cos q (eq. 24a).

    In the conventions' sign for q (elbow down positive) the arm gravity term
    is -m_b r_Gb g cos q_i: the torque that holds the arm (= dV/dq).
    q, x, xdd, qdd: (..., 3) in rad, m, m/s^2, rad/s^2 -> (..., 3) N m.
    """
    lm = lumped_masses(p)
    jac = model.jacobian(p, q, x)
    force = lm["m_nt"][..., None] * (np.asarray(xdd) + lm["g"][..., None] * np.array([0, 0, 1.0]))
    plate = np.einsum("...ji,...j->...i", jac, force)
    arms = lm["I_b"][..., None] * qdd - (lm["mb_rgb"] * lm["g"])[..., None] * np.cos(q)
    return arms + plate


def constant_inertia(model: ModuleType, p, ref: JointReference) -> np.ndarray:
    """I_c (3,): the mean over the reference of the diagonal of M(q_d) (kg m^2),
    the best constant inertia for this task."""
    m = model.mass_matrix(p, ref.q, ref.x)
    return np.mean(np.diagonal(m, axis1=-2, axis2=-1), axis=0)


@dataclass(frozen=True)
class ReferenceSamples:
    """The reference at the control ticks (index k) and advanced by the phase shift."""

    now: JointReference
    ahead: JointReference

    def qd_backward(self, k: int) -> np.ndarray:
        """(q_d[k] - q_d[k-1]) / (t[k] - t[k-1]) (rad/s), the reference velocity
        differenced like the measurement; q-dot_d[0] at k = 0."""
        if k == 0:
            return self.now.qd[0]
        q, t = self.now.q, self.now.t
        return (q[k] - q[k - 1]) / (t[k] - t[k - 1])

    def qd_backward_all(self) -> np.ndarray:
        """``qd_backward`` at every tick, (N, 3) rad/s."""
        return np.array([self.qd_backward(k) for k in range(self.now.t.size)])


class CodoureyBank:
    """B controllers side by side (one per batch row of the plant), sharing the
    controller model ``model`` with parameters ``p`` (12 floats)."""

    def __init__(self, model: ModuleType, p, configs: list[CodoureyConfig],
                 inertia: np.ndarray):
        self.model, self.p, self.configs = model, tuple(map(float, p)), list(configs)
        self.inertia = np.asarray(inertia, dtype=float)
        self.kp = np.array([c.gains.kp for c in configs])[:, None]
        self.kd = np.array([c.gains.kd for c in configs])[:, None]
        kinds = [c.kind for c in configs]
        self.decouple = np.array([c.decouple for c in configs])
        self.use_grav = np.array([c.gravity and c.kind in ("pd", "ff-const") for c in configs])
        self.use_const = np.array([k == "ff-const" for k in kinds])
        self.use_dyn = np.array([k == "ff-dyn" for k in kinds])
        self.use_shift = np.array([k == "ff-dyn-shift" for k in kinds])
        self.gear = np.array([np.broadcast_to(np.asarray(c.gear_stiffness, dtype=float), (3,))
                              for c in configs])
        self._prev_deflection = np.zeros((len(configs), 3))

    def feedforward(self, refs: ReferenceSamples, k: int, friction: bool = True) -> np.ndarray:
        """tau_ff (B, 3) at tick k (N m); without the friction model if not ``friction``."""
        now, ahead = refs.now, refs.ahead
        tau = np.zeros((len(self.configs), 3))
        if self.use_dyn.any() or self.use_shift.any():
            pair = [now, ahead]
            stack = {n: np.stack([getattr(r, n)[k] for r in pair]) for n in ("q", "x", "xdd", "qdd")}
            ff = feedforward_eq24(self.model, self.p, stack["q"], stack["x"], stack["xdd"],
                                  stack["qdd"])
            tau[self.use_dyn] = ff[0]
            tau[self.use_shift] = ff[1]
        tau[self.use_const] = self.inertia * now.qdd[k]
        if self.use_grav.any():
            tau[self.use_grav] = tau[self.use_grav] + self.model.gravity(self.p, now.q[k], now.x[k])
        for b, c in enumerate(self.configs):
            if friction and c.friction.active:
                tau[b] += c.friction.torque((ahead if self.use_shift[b] else now).qd[k])
        return tau

    def feedback(self, q_m: np.ndarray, qd_m: np.ndarray, q_d, qd_d) -> np.ndarray:
        """tau_fb (B, 3): the PD acceleration times M(q_m) (decoupled) or diag(I_c)."""
        a_fb = self.kp * (q_d - q_m) + self.kd * (qd_d - qd_m)
        x_m = self.model.fk(self.p, q_m)
        m = self.model.mass_matrix(self.p, q_m, x_m)
        decoupled = np.einsum("bij,bj->bi", m, a_fb)
        return np.where(self.decouple[:, None], decoupled, self.inertia * a_fb)

    def command(self, refs: ReferenceSamples, k: int, q_m, qd_m) -> tuple[np.ndarray, ...]:
        """(tau, tau_ff, tau_fb), each (B, 3) N m, at tick k; qd_m is the backward
        difference of the measurements (Plant.measure)."""
        ff = self.feedforward(refs, k)
        q_d, qd_d = refs.now.q[k], refs.qd_backward(k)
        if np.isfinite(self.gear).any():
            d = self.deflection(refs, k)
            rate = 0.0 if k == 0 else (d - self._prev_deflection) / (refs.now.t[k] - refs.now.t[k - 1])
            q_d, qd_d, self._prev_deflection = q_d + d, qd_d + rate, d
        fb = self.feedback(q_m, qd_m, q_d, qd_d)
        return ff + fb, ff, fb

    def deflection(self, refs: ReferenceSamples, k: int) -> np.ndarray:
        """(tau_ff - i_motor qdd_d) / k (B, 3) rad: the gearbox deflection of the arm's
        feedforward torque (0 on rows without ``gear_stiffness``); qdd_d of the
        instant the row's feedforward uses."""
        qdd = np.where(self.use_shift[:, None], refs.ahead.qdd[k], refs.now.qdd[k])
        return (self.feedforward(refs, k, friction=False) - self.p[9] * qdd) / self.gear
