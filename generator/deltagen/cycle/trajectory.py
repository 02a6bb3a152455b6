"""Sampled joint trajectories of one whole cycle, and their re-evaluation.

A ``Trajectory`` holds times t (N,) in s and the plate x (N, 3) in m, joints q, qd,
qdd (N, 3) in rad, rad/s, rad/s^2 and the torque tau (N, 3) in N m of the model's
inverse dynamics, tau = M q-ddot + c + g (Codourey eq. 24, 27).  A cycle is a
chain of rest-to-rest legs; the samples are uniform, at most ``DT_MAX`` apart.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import numpy as np

from .path import PlatePath
from .topp import Profile, joint_path

#: Largest sample spacing of a returned trajectory (1 kHz).
DT_MAX = 1e-3


@dataclass(frozen=True)
class Trajectory:
    """Samples of one cycle: t (N,), x, q, qd, qdd, tau (N, 3) (SI)."""

    t: np.ndarray
    x: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray

    @property
    def time(self) -> float:
        return float(self.t[-1])

    def as_json(self) -> dict:
        return {"time_s": self.time, "t": self.t.tolist(), "x": self.x.tolist(),
                "q": self.q.tolist(), "qd": self.qd.tolist(), "qdd": self.qdd.tolist(),
                "tau": self.tau.tolist()}


def sample_times(total: float, dt_max: float = DT_MAX) -> np.ndarray:
    """Uniform times from 0 to ``total`` inclusive, spacing total / ceil(total / dt_max)."""
    n = max(int(np.ceil(total / dt_max - 1e-9)), 1)
    return np.linspace(0.0, total, n + 1)


def profile_state(prof: Profile, t: np.ndarray):
    """(s, s-dot, s-ddot) at times t (N,) in [0, prof.time]: s-ddot = u_i on segment i."""
    t = np.clip(t, 0.0, prof.time)
    i = np.clip(np.searchsorted(prof.t, t, side="right") - 1, 0, prof.u.size - 1)
    tau = t - prof.t[i]
    v0 = np.sqrt(np.maximum(prof.x[i], 0.0))
    u = prof.u[i]
    s = prof.s[i] + v0 * tau + 0.5 * u * tau ** 2
    return np.minimum(s, prof.s[i + 1]), np.maximum(v0 + u * tau, 0.0), u


def sample_leg(model: ModuleType, p, path: PlatePath, prof: Profile, t: np.ndarray):
    """(x, q, qd, qdd) of the leg at times t: qd = q' s-dot, qdd = q' s-ddot + q'' s-dot^2."""
    s, sd, sdd = profile_state(prof, t)
    x, q, dq, ddq = joint_path(model, p, path, s)
    return x, q, dq * sd[:, None], dq * sdd[:, None] + ddq * (sd ** 2)[:, None]


def path_cycle(model: ModuleType, p, legs, dt_max: float = DT_MAX) -> Trajectory:
    """The cycle of ``legs`` [(path, profile), ...], one after the other, sampled at
    <= dt_max; tau from the model's inverse dynamics."""
    total = sum(prof.time for _, prof in legs)
    t = sample_times(total, dt_max)
    parts, start = [], 0.0
    for k, (path, prof) in enumerate(legs):
        last = k == len(legs) - 1
        m = (t >= start) & ((t <= start + prof.time) if last else (t < start + prof.time))
        parts.append(sample_leg(model, p, path, prof, t[m] - start))
        start += prof.time
    x, q, qd, qdd = (np.concatenate(c) for c in zip(*parts))
    return Trajectory(t, x, q, qd, qdd, model.inverse_dynamics(p, q, qd, qdd))


def reevaluated(model: ModuleType, p, traj: Trajectory) -> Trajectory:
    """``traj`` with x = fk(q) and tau = inverse_dynamics(q, qd, qdd) of ``model``
    (the plant: e.g. the rod model for a trajectory planned on the lumped one)."""
    return Trajectory(traj.t, model.fk(p, traj.q), traj.q, traj.qd, traj.qdd,
                      model.inverse_dynamics(p, traj.q, traj.qd, traj.qdd))


def integration_residual(traj: Trajectory) -> tuple[float, float]:
    """How far q-ddot and q-dot are from the derivatives of q-dot and q: the
    trapezoidal integrals of qdd and qd against qd - qd_0 and q - q_0, each worst
    difference relative to the largest |qd| and the largest |q - q_0|."""
    dt = np.diff(traj.t)[:, None]
    qd_int = np.concatenate([np.zeros((1, 3)), np.cumsum(0.5 * dt * (traj.qdd[1:] + traj.qdd[:-1]), 0)])
    q_int = np.concatenate([np.zeros((1, 3)), np.cumsum(0.5 * dt * (traj.qd[1:] + traj.qd[:-1]), 0)])
    e_qd = np.max(np.abs(qd_int - (traj.qd - traj.qd[0]))) / np.max(np.abs(traj.qd))
    e_q = np.max(np.abs(q_int - (traj.q - traj.q[0]))) / np.max(np.abs(traj.q - traj.q[0]))
    return float(e_qd), float(e_q)
