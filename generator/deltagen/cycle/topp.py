"""Time-optimal motion along a fixed plate path by reachability analysis (TOPP-RA).

Along a path X(s) the joints follow q(s) = ik(X(s)), with
    q' = J^-1 X',   q'' = J^-1 (X'' - Jdot(q, q') q')          (Codourey eq. 13, 14, 25)
(J-dot q-dot is quadratic in q-dot, so jdot_qdot(q, x, q') is its part per s-dot^2).
With q-dot = q' s-dot and q-ddot = q' s-ddot + q'' s-dot^2 the model's torque
tau = M q-ddot + c(q, q-dot) + g (eq. 27) becomes
    tau(s) = a(s) s-ddot + b(s) s-dot^2 + c0(s),
    a = M q',  b = M q'' + c(q, q'),  c0 = g.
In x = s-dot^2 and u = s-ddot (constant on each grid segment, x_{i+1} = x_i + 2 d_i u_i)
the limits |tau_j| <= tau_max_j and |q'_j| sqrt(x) <= qd_max_j are linear in (u, x).
They are imposed at both ends of every segment (the 'interpolation' scheme of
Pham & Pham 2018, section III), so that the profile holds them between grid
points to second order in the grid step.

The backward pass computes the controllable sets K_i = [lo_i, hi_i] (K_N = {0}:
rest at the end) by two 2-variable LPs per segment, solved exactly by vertex
enumeration; the forward pass, from x_0 = 0, takes the largest u whose x_{i+1}
stays in K_{i+1}.  That profile is the time-optimal one of the discretised
problem (Pham & Pham 2018, theorem 2).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from types import ModuleType

import numpy as np

from ..description.limits import MotorLimits
from .path import PlatePath


class InfeasiblePathError(ValueError):
    """No rest-to-rest motion along the path holds the limits."""


@dataclass(frozen=True)
class PathDynamics:
    """Along the grid s (N,): plate x (N, 3), q, q' = dq/ds, q'' (N, 3) and the torque
    coefficients a, b, c (N, 3) of tau = a s-ddot + b s-dot^2 + c."""

    s: np.ndarray
    x: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray


def joint_path(model: ModuleType, p, path: PlatePath, s, side: str = "right"):
    """(x, q, q', q'') at path coordinates s (N,), each (N, 3), through the kernels.
    Raises InfeasiblePathError naming the first unreachable or singular point."""
    x, d1, d2 = path.evaluate(s, side)
    q = model.ik(p, x)
    jinv = model.jacobian_inverse(p, q, x)
    dq = np.einsum("nij,nj->ni", jinv, d1)
    ddq = np.einsum("nij,nj->ni", jinv, d2 - model.jdot_qdot(p, q, x, dq))
    bad = ~np.all(np.isfinite(dq) & np.isfinite(ddq), axis=1)
    if np.any(bad):
        k = int(np.argmax(bad))
        raise InfeasiblePathError(f"path point s = {float(np.asarray(s).reshape(-1)[k]):.4g}, "
                                  f"X = {np.round(x[k], 4).tolist()} m is unreachable or "
                                  "singular for this robot")
    return x, q, dq, ddq


def path_dynamics(model: ModuleType, p, path: PlatePath, s, side: str = "right") -> PathDynamics:
    """a, b, c of the torque along the path at s (N,) from the emitted kernels."""
    x, q, dq, ddq = joint_path(model, p, path, s, side)
    m = model.mass_matrix(p, q, x)
    a = np.einsum("nij,nj->ni", m, dq)
    b = np.einsum("nij,nj->ni", m, ddq) + model.coriolis(p, q, x, dq)
    return PathDynamics(np.asarray(s, float), x, q, dq, ddq, a, b, model.gravity(p, q, x))


@dataclass(frozen=True)
class Profile:
    """Optimal profile on the grid s (N+1,): x = s-dot^2 (N+1,), u = s-ddot (N,),
    node times t (N+1,) in s; time = t[-1]."""

    s: np.ndarray
    x: np.ndarray
    u: np.ndarray
    t: np.ndarray

    @property
    def time(self) -> float:
        return float(self.t[-1])


def segment_constraints(start: PathDynamics, end: PathDynamics, ds: np.ndarray,
                        limits: MotorLimits):
    """A (N, 15, 2), g (N, 15): rows [u, x] of segment i, at its start (the piece
    after s_i) and its end (the piece before s_{i+1}, with x_{i+1} = x + 2 ds u)."""
    tmax = np.asarray(limits.tau_max)
    vmax = np.asarray(limits.qd_max)
    n = ds.size
    two = 2.0 * ds[:, None]
    a_end = end.a + two * end.b
    rows = [np.stack([start.a, start.b], -1), np.stack([-start.a, -start.b], -1),
            np.stack([a_end, end.b], -1), np.stack([-a_end, -end.b], -1)]
    rhs = [tmax - start.c, tmax + start.c, tmax - end.c, tmax + end.c]
    with np.errstate(divide="ignore"):
        x_start = np.min((vmax / np.abs(start.dq)) ** 2, axis=1)
        x_end = np.min((vmax / np.abs(end.dq)) ** 2, axis=1)
    rows += [np.stack([np.zeros(n), np.ones(n)], -1)[:, None],
             np.stack([2.0 * ds, np.ones(n)], -1)[:, None],
             np.tile([0.0, -1.0], (n, 1))[:, None]]
    rhs += [np.minimum(x_start, 1e12)[:, None], np.minimum(x_end, 1e12)[:, None], np.zeros((n, 1))]
    a = np.concatenate(rows, axis=1)
    g = np.concatenate(rhs, axis=1)
    norm = np.linalg.norm(a, axis=-1)
    return a / norm[..., None], g / norm


def _pairs(rows: int) -> tuple[np.ndarray, np.ndarray]:
    j, k = np.array(list(combinations(range(rows), 2))).T
    return j, k


def _x_range(a: np.ndarray, g: np.ndarray, jk) -> tuple[float, float]:
    """(min x, max x) over the polygon a [u, x] <= g (rows normalised), by its
    vertices; (nan, nan) when it is empty."""
    j, k = jk
    det = a[j, 0] * a[k, 1] - a[j, 1] * a[k, 0]
    ok = np.abs(det) > 1e-12
    det = np.where(ok, det, 1.0)
    u = (g[j] * a[k, 1] - a[j, 1] * g[k]) / det
    x = (a[j, 0] * g[k] - g[j] * a[k, 0]) / det
    slack = a[:, 0, None] * u[None] + a[:, 1, None] * x[None] - g[:, None]
    feasible = ok & np.all(slack <= 1e-9 * (1.0 + np.abs(g))[:, None], axis=0)
    if not np.any(feasible):
        return np.nan, np.nan
    xs = x[feasible]
    return float(max(np.min(xs), 0.0)), float(np.max(xs))


def controllable_sets(a: np.ndarray, g: np.ndarray, ds: np.ndarray) -> np.ndarray:
    """K_i = [lo_i, hi_i] (N+1, 2) of x = s-dot^2 from which rest at s_N can be
    reached; NaN rows from the first segment (going back) that cannot."""
    n = ds.size
    sets = np.full((n + 1, 2), np.nan)
    sets[n] = 0.0
    jk = _pairs(a.shape[1] + 2)
    for i in range(n - 1, -1, -1):
        lo, hi = sets[i + 1]
        c = np.hypot(2.0 * ds[i], 1.0)
        rows = np.vstack([a[i], [[2.0 * ds[i] / c, 1.0 / c], [-2.0 * ds[i] / c, -1.0 / c]]])
        sets[i] = _x_range(rows, np.concatenate([g[i], [hi / c, -lo / c]]), jk)
        if np.isnan(sets[i, 0]):
            break
    return sets


def forward_profile(a: np.ndarray, g: np.ndarray, ds: np.ndarray, sets: np.ndarray):
    """x (N+1,), u (N,): from x_0 = 0 the largest u of each segment that keeps
    x_{i+1} in K_{i+1}."""
    n = ds.size
    x = np.zeros(n + 1)
    u = np.zeros(n)
    for i in range(n):
        lo, hi = sets[i + 1]
        au, ax, gi = a[i, :, 0], a[i, :, 1], g[i]
        bound = gi - ax * x[i]
        up = au > 1e-12
        u_max = min(np.min(bound[up] / au[up]), (hi - x[i]) / (2.0 * ds[i]))
        x[i + 1] = min(max(x[i] + 2.0 * ds[i] * u_max, lo, 0.0), hi)
        u[i] = (x[i + 1] - x[i]) / (2.0 * ds[i])
    x[n] = 0.0
    u[n - 1] = (x[n] - x[n - 1]) / (2.0 * ds[n - 1])
    return x, u


def node_times(s: np.ndarray, x: np.ndarray) -> np.ndarray:
    """t (N+1,): segment i takes 2 ds_i / (sqrt x_i + sqrt x_{i+1}) (constant s-ddot)."""
    v = np.sqrt(np.maximum(x, 0.0))
    return np.concatenate([[0.0], np.cumsum(2.0 * np.diff(s) / (v[:-1] + v[1:]))])


def path_grid(path: PlatePath, n: int) -> np.ndarray:
    """n + 1 grid points over [0, length]: uniform, with every joint between pieces
    moved onto its nearest grid point (so no segment straddles a jump of X'')."""
    s = np.linspace(0.0, path.length, n + 1)
    for b in path.breaks[1:-1]:
        k = int(np.argmin(np.abs(s - b)))
        if 0 < k < n:
            s[k] = b
    return s


def topp(model: ModuleType, p, path: PlatePath, limits: MotorLimits, n: int = 1000) -> Profile:
    """Time-optimal rest-to-rest profile along ``path`` on n segments (see module doc).

    Raises InfeasiblePathError when no motion holds the limits (e.g. gravity alone
    exceeds tau_max), naming where the controllable sets end.
    """
    if n < 2:
        raise ValueError(f"grid segments = {n!r}: need >= 2")
    s = path_grid(path, n)
    start = path_dynamics(model, p, path, s[:-1], "right")
    end = path_dynamics(model, p, path, s[1:], "left")
    a, g = segment_constraints(start, end, np.diff(s), limits)
    sets = controllable_sets(a, g, np.diff(s))
    if np.isnan(sets[0, 0]) or sets[0, 0] > 0.0:
        k = int(np.flatnonzero(np.isnan(sets[:, 0])).max()) if np.isnan(sets[:, 0]).any() else 0
        tau_rest = np.abs(start.c).max(axis=0)
        raise InfeasiblePathError(
            f"no rest-to-rest motion along the path holds the limits (none from s = "
            f"{s[k]:.4g} m on); largest gravity torque at rest {np.round(tau_rest, 2).tolist()} "
            f"N m against tau_max {list(limits.tau_max)} N m")
    x, u = forward_profile(a, g, np.diff(s), sets)
    return Profile(s, x, u, node_times(s, x))
