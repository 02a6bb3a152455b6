"""What a cycle result says: which limit is active where, and the JSON contract."""

from __future__ import annotations

import numpy as np

from ..description.limits import MotorLimits
from .trajectory import Trajectory

#: A limit counts as active where |value| >= ACTIVE x limit.
ACTIVE = 0.99


def active_spans(traj: Trajectory, limits: MotorLimits, gap: float = 5e-3):
    """[(name, t_start, t_end)]: the time spans (s) where each limit is active
    (|tau_j| or |qd_j| >= ACTIVE x its limit), spans closer than ``gap`` merged."""
    spans = []
    for name, values, lim in (("tau", traj.tau, limits.tau_max), ("qd", traj.qd, limits.qd_max)):
        for j in range(3):
            on = np.abs(values[:, j]) >= ACTIVE * lim[j]
            idx = np.flatnonzero(on)
            if idx.size == 0:
                continue
            breaks = np.flatnonzero(np.diff(traj.t[idx]) > gap)
            starts = np.concatenate([[idx[0]], idx[breaks + 1]])
            ends = np.concatenate([idx[breaks], [idx[-1]]])
            spans += [(f"{name}_{j + 1}", float(traj.t[a]), float(traj.t[b]))
                      for a, b in zip(starts, ends)]
    return sorted(spans, key=lambda s: (s[1], s[0]))


def active_share(traj: Trajectory, limits: MotorLimits) -> dict[str, float]:
    """Share of the cycle's samples where each limit is active (names with any)."""
    out = {}
    for name, values, lim in (("tau", traj.tau, limits.tau_max), ("qd", traj.qd, limits.qd_max)):
        for j in range(3):
            share = float(np.mean(np.abs(values[:, j]) >= ACTIVE * lim[j]))
            if share > 0.0:
                out[f"{name}_{j + 1}"] = share
    return out


def format_spans(spans, legs_time: float) -> list[str]:
    """One line per span, split at the place point (t = legs_time), naming the leg."""
    parts = []
    for name, a, b in spans:
        parts += ([(name, a, legs_time), (name, legs_time, b)] if a < legs_time < b
                  else [(name, a, b)])
    lines = []
    for name, a, b in sorted(parts, key=lambda s: (s[1], s[0])):
        leg = "pick -> place" if a < legs_time else "place -> pick"
        lines.append(f"    {name:<6} t = {a:6.3f} .. {b:6.3f} s  ({leg})")
    return lines


def plant_ratios(res, plant) -> dict[str, float]:
    """Peak |tau| / tau_max of both trajectories re-evaluated on ``plant`` (a module)."""
    from .trajectory import reevaluated
    from .verify import torque_ratio

    p = res.setup.robot.as_tuple()
    return {k: torque_ratio(reevaluated(plant, p, tr), res.setup.limits)
            for k, tr in (("fixed_path", res.fixed), ("free_path", res.free)) if tr is not None}


def result_json(res, robot_name: str) -> dict:
    """The contract of ``deltagen cycle --json``."""
    lim = res.setup.limits
    out = {"robot": robot_name, "payload_kg": res.setup.robot.m_payload,
           "model": res.setup.model,
           "limits": {"tau_max": list(lim.tau_max), "qd_max": list(lim.qd_max),
                      "source": lim.source},
           "path": {"x": res.path_points().tolist(), "scale": res.scale,
                    "kind": "user" if res.setup.points is not None else "rating cycle"},
           "fixed_path": res.fixed.as_json(),
           "free_path": res.free.as_json() if res.free is not None else None,
           "cycles_per_minute": {"fixed_path": 60.0 / res.fixed.time,
                                 "free_path": 60.0 / res.free.time if res.free else None},
           "active_limits": {"fixed_path": active_share(res.fixed, lim),
                             "free_path": active_share(res.free, lim) if res.free else {}},
           "timings_s": res.timings}
    if res.plant_check:
        out["plant_check"] = res.plant_check
    if res.solutions:
        out["free_path"]["ipopt"] = [{"status": s.status, "iterations": s.iterations}
                                     for s in res.solutions]
    return out
