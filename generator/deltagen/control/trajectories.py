"""Reference trajectories: the pick-and-place benchmark cycle, straight lines,
a conveyor target, and their conversion to joint references.

Cartesian profiles are sums of rest-to-rest moves, each a degree-7 polynomial
in normalised time whose velocity, acceleration and jerk vanish at both ends,
so any sum of them (overlapping or not) has continuous position, velocity,
acceleration and jerk.  Positions in m, time in s, frame {R} of the
conventions (z up).

Joint references follow from the Cartesian ones through the kernels:
q = ik(X), q-dot = J^-1 X-dot, q-ddot = J^-1 (X-ddot - J-dot q-dot)
(Codourey eq. 13, 14, 25).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import numpy as np

from ._checks import check_positive


def smoothstep7(u: np.ndarray) -> tuple[np.ndarray, ...]:
    """s(u) = 35u^4 - 84u^5 + 70u^6 - 20u^7 and its first three derivatives in u.

    u: any shape, clamped to [0, 1].  s(0) = 0, s(1) = 1, s', s'', s''' vanish
    at both ends.  Peaks: max s' = 35/16, max |s''| = 7.513, max |s'''| = 52.5.
    """
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    s = u ** 4 * (35.0 + u * (-84.0 + u * (70.0 - 20.0 * u)))
    s1 = 140.0 * u ** 3 * (1.0 - u) ** 3
    s2 = 420.0 * u ** 2 * (1.0 - u) ** 2 * (1.0 - 2.0 * u)
    s3 = 840.0 * u * (1.0 - u) * (5.0 * u * u - 5.0 * u + 1.0)
    return s, s1, s2, s3


@dataclass(frozen=True)
class Move:
    """One rest-to-rest displacement: X gains ``delta`` (m, 3) from ``start``
    to ``start + duration`` (s) along the degree-7 profile."""

    start: float
    duration: float
    delta: tuple[float, float, float]

    def __post_init__(self) -> None:
        check_positive(self, "duration", unit="s")
        if not np.isfinite(self.start):
            raise ValueError(f"Move.start = {self.start!r} s: must be finite")


@dataclass(frozen=True)
class CartesianTrajectory:
    """X(t) = x0 + sum_k delta_k s((t - start_k) / duration_k) (+ velocity t).

    ``velocity`` (m/s, 3) adds a constant drift (the conveyor target).
    ``period`` (s) makes the trajectory repeat (0: no repetition).
    """

    x0: tuple[float, float, float]
    moves: tuple[Move, ...] = ()
    velocity: tuple[float, float, float] = (0.0, 0.0, 0.0)
    period: float = 0.0

    def evaluate(self, t, order: int = 2) -> tuple[np.ndarray, ...]:
        """(X, X-dot, X-ddot[, jerk]) at times t (any shape) -> each (..., 3).

        order: highest derivative returned, 2 or 3.  Units m, m/s, m/s^2, m/s^3.
        """
        t = np.asarray(t, dtype=float)
        tl = np.mod(t, self.period) if self.period > 0 else t
        out = [np.broadcast_to(np.asarray(self.x0, float), t.shape + (3,)).copy()]
        out.append(np.broadcast_to(np.asarray(self.velocity, float), t.shape + (3,)).copy())
        out += [np.zeros(t.shape + (3,)) for _ in range(order - 1)]
        out[0] += t[..., None] * np.asarray(self.velocity, float)
        for mv in self.moves:
            d = np.asarray(mv.delta, float)
            derivs = smoothstep7((tl - mv.start) / mv.duration)
            for k in range(order + 1):
                out[k] += derivs[k][..., None] * d / mv.duration ** k
        return tuple(out)


def straight_line(x_start, x_end, duration: float, start: float = 0.0) -> CartesianTrajectory:
    """Rest-to-rest straight line from x_start to x_end (m, 3) in ``duration`` s."""
    x0 = np.asarray(x_start, float)
    delta = np.asarray(x_end, float) - x0
    return CartesianTrajectory(tuple(x0), (Move(start, duration, tuple(delta)),))


def conveyor(x_start, velocity) -> CartesianTrajectory:
    """Target moving at constant velocity (m/s, 3) from x_start (m, 3):
    X(t) = x_start + velocity t, the thesis's x-dot_d = alpha (section 3.2.2)."""
    return CartesianTrajectory(tuple(np.asarray(x_start, float)), (),
                               tuple(np.asarray(velocity, float)))


@dataclass(frozen=True)
class PickPlaceConfig:
    """The pick-and-place benchmark cycle: ``height`` up, ``width`` across,
    ``height`` down and back (industry's 25/305/25 mm cycle), centred on
    ``centre`` (m) with the across move along ``heading`` (rad from x).

    cycle_time: one full cycle there and back (s).
    vertical_share: duration of a vertical move / duration of the across move.
    overlap: fraction of each vertical move overlapped by the across move
      (rounds the corners; 0 gives a sharp gate with stops at the corners).
    dwell: pause at each end of the cycle (s).
    """

    centre: tuple[float, float, float]
    cycle_time: float = 0.8
    width: float = 0.305
    height: float = 0.025
    heading: float = 0.0
    vertical_share: float = 0.4
    overlap: float = 0.5
    dwell: float = 0.0

    def __post_init__(self) -> None:
        check_positive(self, "cycle_time", unit="s")
        check_positive(self, "width", "height", unit="m")
        if not 0.0 <= self.overlap < 1.0:
            raise ValueError(f"PickPlaceConfig.overlap = {self.overlap!r}: must be in [0, 1)")
        if not self.vertical_share > 0.0:
            raise ValueError(
                f"PickPlaceConfig.vertical_share = {self.vertical_share!r}: must be > 0")
        if not 0.0 <= self.dwell < self.cycle_time / 2:
            raise ValueError(f"PickPlaceConfig.dwell = {self.dwell!r} s: must be in "
                             f"[0, cycle_time / 2 = {self.cycle_time / 2!r})")
        if len(self.centre) != 3 or not np.all(np.isfinite(self.centre)):
            raise ValueError(f"PickPlaceConfig.centre = {self.centre!r}: must be 3 finite numbers")

    def durations(self) -> tuple[float, float]:
        """(T_vertical, T_across) in s, from the half cycle
        T_c/2 - dwell = 2 T_v (1 - overlap) + T_h with T_v = vertical_share T_h."""
        t_h = (self.cycle_time / 2 - self.dwell) / (1.0 + 2.0 * self.vertical_share
                                                      * (1.0 - self.overlap))
        return self.vertical_share * t_h, t_h


def pick_and_place(cfg: PickPlaceConfig) -> CartesianTrajectory:
    """The benchmark cycle as a periodic CartesianTrajectory starting at rest
    at the first pick point, (centre - width/2 along heading)."""
    t_v, t_h = cfg.durations()
    u = np.array([np.cos(cfg.heading), np.sin(cfg.heading), 0.0])
    up, across = np.array([0.0, 0.0, cfg.height]), cfg.width * u
    x0 = np.asarray(cfg.centre, float) - across / 2
    moves, t = [], 0.0
    for sign in (1.0, -1.0):
        moves.append(Move(t, t_v, tuple(up)))
        t_across = t + (1.0 - cfg.overlap) * t_v
        moves.append(Move(t_across, t_h, tuple(sign * across)))
        t_down = t_across + t_h - cfg.overlap * t_v
        moves.append(Move(t_down, t_v, tuple(-up)))
        t = t_down + t_v + cfg.dwell
    return CartesianTrajectory(tuple(x0), tuple(moves), period=cfg.cycle_time)


@dataclass(frozen=True)
class JointReference:
    """Sampled reference: times t (N,), Cartesian X, Xd, Xdd (N, 3) in m, m/s,
    m/s^2 and joint q, qd, qdd (N, 3) in rad, rad/s, rad/s^2."""

    t: np.ndarray
    x: np.ndarray
    xd: np.ndarray
    xdd: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray


def joint_reference(model: ModuleType, p, traj: CartesianTrajectory, t) -> JointReference:
    """Joint reference of ``traj`` at times t (N,) through the kernels of ``model``:
    q = ik(X), qd = J^-1 Xd, qdd = J^-1 (Xdd - Jdot qd) (Codourey eq. 13, 25).

    Raises ValueError naming the first time at which the reference leaves the
    workspace or meets a singularity.
    """
    t = np.asarray(t, dtype=float)
    x, xd, xdd = traj.evaluate(t)
    q = model.ik(p, x)
    jinv = model.jacobian_inverse(p, q, x)
    qd = np.einsum("...ij,...j->...i", jinv, xd)
    qdd = np.einsum("...ij,...j->...i", jinv, xdd - model.jdot_qdot(p, q, x, qd))
    bad = ~np.all(np.isfinite(q) & np.isfinite(qd) & np.isfinite(qdd), axis=-1)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise ValueError(f"reference at t = {t[k]:.4f} s, X = {np.round(x[k], 4).tolist()} m "
                         "is unreachable or singular for this robot")
    return JointReference(t, x, xd, xdd, q, qd, qdd)
