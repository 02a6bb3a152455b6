"""The sampled joint loop in simulation, beside its analysis (control/loop.py).

The robot rests at q0 (gravity held); the decoupled PD of control/controllers.py
(tau = M(q_m) (K_p e + K_d (e_k - e_(k-1)) / dt) + g(q_d)) takes a small
reference step delta on every joint.  Plant and controller share the lumped
model with the same parameters, no noise and no quantisation: the only gap to
the linear analysis is the robot's nonlinearity at a step of delta.

* ``step_response``: the joint angles over time, for B gain factors at once.
* ``simulated_bandwidth``: T(exp(j w dt)) = sum_k (y_k - y_(k-1)) exp(-j w k dt)
  of the step response y / delta (it has settled by the end), and its first
  -3 dB frequency.
* ``simulated_stability_limit``: the gain factor kappa (both gains x kappa) at
  which the oscillation stops decaying, from the growth of the increments
  e_k - e_(k-1) between the last two windows of the run, interpolated in log
  kappa between the last decaying and the first growing factor of a sweep.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from ..description.limits import GearboxCompliance
from .loop import JointLoop
from .plant import Plant, PlantConfig, link_params


def step_response(model: ModuleType, p, q0, loop: JointLoop, kappas, delta: float = 1e-4,
                  duration: float = 0.5, substeps: int = 2) -> np.ndarray:
    """Encoder angles minus their start (B, N + 1, 3) at the ticks, one row per gain
    factor of ``kappas`` (B,), after a step of ``delta`` rad at t = 0 on every
    joint (gravity fed forward at q0 + delta)."""
    kap = np.asarray(kappas, dtype=float)[:, None]
    b, n = kap.shape[0], int(round(duration / loop.dt))
    gearbox = None
    if np.isfinite(loop.stiffness):
        if abs(loop.j_motor - float(p[9])) > 1e-12 * float(p[9]):
            raise ValueError(f"JointLoop.j_motor = {loop.j_motor!r} kg m^2 is not the robot's "
                             f"i_motor {float(p[9])!r}: use two_mass_loop")
        gearbox = GearboxCompliance((loop.stiffness,) * 3, (loop.damping,) * 3)
    cfg = PlantConfig(dt=loop.dt, substeps=substeps, motor_lag=loop.motor_lag,
                      encoder_counts=0, delay=loop.delay, gearbox=gearbox, encoder=loop.encoder)
    q0 = np.repeat(np.asarray(q0, dtype=float).reshape(1, 3), b, 0)
    plant = Plant(model, p, cfg, q0, np.zeros((b, 3)))
    plant.hold_torque()
    start = plant.measure()[0]            # the encoder at rest (theta = q + g / k on the motor)
    q_d = start + delta
    g_d = model.gravity(p, q0 + delta, model.fk(p, q0 + delta))
    prev_e = np.zeros((b, 3))             # e_(-1) = 0: the step enters the derivative too
    out = np.empty((b, n + 1, 3))
    for k in range(n + 1):
        q_m, _ = plant.measure()
        out[:, k] = q_m - start
        if k == n:
            break
        e = q_d - q_m
        a = kap * (loop.kp * e + loop.kd * (e - prev_e) / loop.dt)
        m = model.mass_matrix(p, q_m, model.fk(p, q_m))
        plant.step(np.einsum("bij,bj->bi", m, a) + g_d)
        prev_e = e
    return out


def simulated_bandwidth(model: ModuleType, p, q0, loop: JointLoop, delta: float = 1e-4,
                        duration: float = 0.35) -> float:
    """First w (rad/s) where |T| of the simulated step response (joint 1) falls
    below 1 / sqrt(2); the response must have settled (else ValueError)."""
    y = step_response(model, p, q0, loop, [1.0], delta, duration)[0, :, 0] / delta
    if abs(y[-1] - 1.0) > 1e-3 or abs(y[-1] - y[-2]) > 1e-6:
        raise ValueError(f"the step response has not settled in {duration!r} s "
                         f"(y_end = {y[-1]:.6g}): run longer")
    h = np.diff(np.concatenate([[0.0], y]))
    w = np.linspace(0.05 * loop.omega, np.pi / loop.dt, 20000)
    t = np.abs(np.exp(-1j * np.outer(w, np.arange(h.size)) * loop.dt) @ h)
    below = np.flatnonzero(t < np.sqrt(0.5))
    if below.size == 0:
        return float("nan")
    i = below[0]
    return float(w[i - 1] + (np.sqrt(0.5) - t[i - 1]) * (w[i] - w[i - 1]) / (t[i] - t[i - 1]))


def growth(model: ModuleType, p, q0, loop: JointLoop, kappas, delta: float = 1e-6,
           duration: float = 0.2, window: float = 0.04) -> np.ndarray:
    """Per gain factor (B,): max |e_k - e_(k-1)| over the last ``window`` seconds
    divided by that over the window before (> 1: the loop is unstable)."""
    y = step_response(model, p, q0, loop, kappas, delta, duration)
    inc = np.abs(np.diff(y[..., 0], axis=1))
    m = int(round(window / loop.dt))
    return np.max(inc[:, -m:], axis=1) / np.max(inc[:, -2 * m:-m], axis=1)


def simulated_stability_limit(model: ModuleType, p, q0, loop: JointLoop, kappas,
                              **kw) -> float:
    """kappa where ``growth`` crosses 1, interpolated in log kappa; ``kappas`` an
    increasing sweep with a decaying first and a growing last entry."""
    kap = np.asarray(kappas, dtype=float)
    g = np.log(growth(model, p, q0, loop, kap, **kw))
    up = np.flatnonzero((g[:-1] < 0) & (g[1:] >= 0))
    if up.size == 0:
        raise ValueError(f"no crossing of the growth in kappa {kap[0]:g}..{kap[-1]:g}: "
                         f"log growth {g[0]:.3g}..{g[-1]:.3g}")
    i = up[0]
    lk = np.log(kap[i]) + (0.0 - g[i]) * np.log(kap[i + 1] / kap[i]) / (g[i + 1] - g[i])
    return float(np.exp(lk))


def simulated_margins(model: ModuleType, p, q0, loop: JointLoop, gain_margin: float,
                      spread: float = 0.06, duration: float = 0.35) -> tuple[float, float]:
    """(stability limit, bandwidth) of the simulated loop: the limit searched on four
    gain factors within +-spread of the predicted ``gain_margin``, the bandwidth
    of a step response of ``duration`` seconds."""
    kappas = np.geomspace((1 - spread) * gain_margin, (1 + spread) * gain_margin, 4)
    return (simulated_stability_limit(model, p, q0, loop, kappas),
            simulated_bandwidth(model, p, q0, loop, duration=duration))


def two_mass_loop(model: ModuleType, p, q0, base: JointLoop, gearbox: GearboxCompliance,
                  encoder: str = "motor") -> JointLoop:
    """``base`` with the gearbox of joint 1: J_m = i_motor, J_l = the row sum of the
    arm side's mass matrix at q0 (the inertia of a step on every joint at a
    symmetric q0)."""
    p_l = link_params(p)
    q0 = np.asarray(q0, dtype=float)
    j_l = float(np.sum(model.mass_matrix(p_l, q0, model.fk(p_l, q0))[..., 0, :]))
    return JointLoop(omega=base.omega, zeta=base.zeta, dt=base.dt, motor_lag=base.motor_lag,
                     delay=base.delay, stiffness=gearbox.stiffness[0],
                     damping=gearbox.damping[0], j_motor=float(p[9]), j_link=j_l,
                     encoder=encoder)
