"""Jerk-limited point-to-point motion, the Python reference of the C generator
(examples/controller/delta_jerk.c).

The time-optimal rest-to-rest "double S" profile of a path coordinate s from 0
to L under |s'| <= v_max, |s''| <= a_max, |s'''| <= j_max (Biagiotti and
Melchiorri, Trajectory Planning for Automatic Machines and Robots, 2008,
section 3.4, with zero boundary velocities): seven phases of jerk
+j, 0, -j, 0, -j, 0, +j and durations T_j, T_a - 2T_j, T_j, T_v, T_j,
T_a - 2T_j, T_j.  A straight Cartesian line X0 -> X1 follows it:
X(t) = X0 + u s(t), u = (X1 - X0) / L.  Units m, s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import check_positive


@dataclass(frozen=True)
class JerkLimits:
    """Path limits: speed v_max (m/s), acceleration a_max (m/s^2), jerk j_max (m/s^3)."""

    v_max: float
    a_max: float
    j_max: float

    def __post_init__(self) -> None:
        check_positive(self, "v_max", unit="m/s")
        check_positive(self, "a_max", unit="m/s^2")
        check_positive(self, "j_max", unit="m/s^3")


@dataclass(frozen=True)
class JerkProfile:
    """A planned profile: length L (m), jerk j (m/s^3), phase durations T_j, T_a, T_v (s)."""

    length: float
    jerk: float
    t_j: float
    t_a: float
    t_v: float

    @property
    def duration(self) -> float:
        """2 T_a + T_v (s)."""
        return 2.0 * self.t_a + self.t_v

    def phases(self) -> tuple[np.ndarray, np.ndarray]:
        """(durations (7,), jerks (7,)) of the seven phases."""
        t_c = self.t_a - 2.0 * self.t_j
        j = self.jerk
        return (np.array([self.t_j, t_c, self.t_j, self.t_v, self.t_j, t_c, self.t_j]),
                np.array([j, 0.0, -j, 0.0, -j, 0.0, j]))

    def evaluate(self, t) -> np.ndarray:
        """(s, s', s'', s''') at times t (any shape) -> (..., 4); rest at 0 before
        the start, at L from the end on."""
        t = np.asarray(t, dtype=float)
        out = np.zeros(t.shape + (4,))
        if self.length == 0.0:
            return out
        dur, jerk = self.phases()
        starts = np.concatenate([[0.0], np.cumsum(dur)[:-1]])
        # state (s, s', s'') at the start of every phase, by exact integration
        state = np.zeros((7, 3))
        for k in range(1, 7):
            s, v, a = state[k - 1]
            h, jk = dur[k - 1], jerk[k - 1]
            state[k] = (s + v * h + a * h ** 2 / 2 + jk * h ** 3 / 6, v + a * h + jk * h ** 2 / 2,
                        a + jk * h)
        k = np.clip(np.searchsorted(starts, t, side="left") - 1, 0, 6)
        h = t - starts[k]
        s0, v0, a0 = state[k].T if t.ndim else state[k]
        jk = jerk[k]
        out[..., 0] = s0 + v0 * h + a0 * h ** 2 / 2 + jk * h ** 3 / 6
        out[..., 1] = v0 + a0 * h + jk * h ** 2 / 2
        out[..., 2] = a0 + jk * h
        out[..., 3] = jk
        out[t <= 0.0] = 0.0
        end = t >= self.duration
        out[end] = 0.0
        out[end, ..., 0] = self.length
        return out


def plan_profile(length: float, limits: JerkLimits) -> JerkProfile:
    """The time-optimal rest-to-rest profile over ``length`` (m, >= 0):
    T_j = a/j and T_a = T_j + v/a if v j >= a^2, else T_j = sqrt(v/j), T_a = 2T_j;
    T_v = L/v - T_a; if that is negative, v_max is not reached and T_v = 0 with
    T_a = T_j/2 + sqrt(T_j^2/4 + L/a) (T_j = a/j) if L >= 2a^3/j^2, else
    T_j = (L/(2j))^(1/3), T_a = 2T_j."""
    if not (np.isfinite(length) and length >= 0.0):
        raise ValueError(f"length = {length!r} m: must be finite and >= 0")
    v, a, j = limits.v_max, limits.a_max, limits.j_max
    if length == 0.0:
        return JerkProfile(0.0, 0.0, 0.0, 0.0, 0.0)
    if v * j >= a * a:
        t_j, t_a = a / j, a / j + v / a
    else:
        t_j = np.sqrt(v / j)
        t_a = 2.0 * t_j
    t_v = length / v - t_a
    if t_v < 0.0:
        t_v = 0.0
        if length >= 2.0 * a ** 3 / j ** 2:
            t_j = a / j
            t_a = t_j / 2.0 + np.sqrt(t_j ** 2 / 4.0 + length / a)
        else:
            t_j = np.cbrt(length / (2.0 * j))
            t_a = 2.0 * t_j
    return JerkProfile(float(length), float(j), float(t_j), float(t_a), float(t_v))


@dataclass(frozen=True)
class JerkLine:
    """The straight line x0 -> x1 (m, 3) along a planned profile, starting at
    ``start`` (s); ``evaluate`` has the signature of
    ``trajectories.CartesianTrajectory.evaluate`` so ``joint_reference`` takes it."""

    x0: tuple[float, float, float]
    x1: tuple[float, float, float]
    profile: JerkProfile
    start: float = 0.0

    def evaluate(self, t, order: int = 2) -> tuple[np.ndarray, ...]:
        """(X, X-dot, X-ddot[, jerk]) at times t -> each (..., 3); X = x1 from the end on."""
        t = np.asarray(t, dtype=float) - self.start
        x0, x1 = np.asarray(self.x0, float), np.asarray(self.x1, float)
        length = self.profile.length
        u = (x1 - x0) / length if length > 0.0 else np.zeros(3)
        s = self.profile.evaluate(t)
        out = [x0 + s[..., :1] * u] + [s[..., k:k + 1] * u for k in range(1, order + 1)]
        out[0] = np.where((t >= self.profile.duration)[..., None], x1, out[0])
        return tuple(out)


def jerk_line(x0, x1, limits: JerkLimits, start: float = 0.0) -> JerkLine:
    """Plan the straight line x0 -> x1 (m, 3) under ``limits``."""
    x0, x1 = np.asarray(x0, float), np.asarray(x1, float)
    if x0.shape != (3,) or x1.shape != (3,) or not np.all(np.isfinite(np.r_[x0, x1])):
        raise ValueError(f"jerk_line: x0 = {x0.tolist()}, x1 = {x1.tolist()}: must be 3 finite "
                         "numbers each")
    prof = plan_profile(float(np.linalg.norm(x1 - x0)), limits)
    return JerkLine(tuple(x0), tuple(x1), prof, start)
