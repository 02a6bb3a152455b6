"""How a cycle planned on one model fares on another plant (the lumped model's
optimum driven on the forearms-as-rods model), and the torque margin that makes
it hold there."""

from __future__ import annotations

from dataclasses import dataclass, replace
from types import ModuleType

import numpy as np

from ..description.limits import MotorLimits
from .topp import topp
from .trajectory import Trajectory, path_cycle, reevaluated


def torque_ratio(traj: Trajectory, limits: MotorLimits) -> float:
    """max_j,t |tau_j(t)| / tau_max_j (> 1: over the limit)."""
    return float(np.max(np.abs(traj.tau) / np.asarray(limits.tau_max)))


@dataclass(frozen=True)
class PlantMargin:
    """ratio: the planned optimum's peak |tau| / tau_max on the plant (1 + excess);
    factor: the share of tau_max to plan with so that the plant holds the limits;
    ratio_after: the plant's peak ratio of that plan (<= 1); time, time_after: cycle
    times (s) of the two plans."""

    ratio: float
    factor: float
    ratio_after: float
    time: float
    time_after: float


def plant_margin(plan, plant: ModuleType, p, limits: MotorLimits, rounds: int = 8) -> PlantMargin:
    """Plan with tau_max x factor (``plan(limits) -> Trajectory`` on the planning
    model), re-evaluate on ``plant``; factor starts at 1 and shrinks by the plant's
    peak ratio (and 0.1 % more) until the plant holds tau_max."""
    factor, first, ratio = 1.0, None, np.nan
    for _ in range(rounds):
        traj = plan(replace(limits, tau_max=tuple(factor * v for v in limits.tau_max)))
        ratio = torque_ratio(reevaluated(plant, p, traj), limits)
        first = first or (ratio, traj.time)
        if ratio <= 1.0:
            return PlantMargin(first[0], factor, ratio, first[1], traj.time)
        factor /= ratio * 1.001
    raise ValueError(f"no torque margin found in {rounds} rounds (last plant ratio {ratio:.4f})")


def fixed_planner(model: ModuleType, p, legs, grid: int = 1000):
    """``plan`` of the fixed path: TOPP on ``model`` for each leg."""
    def plan(limits: MotorLimits) -> Trajectory:
        profiles = [topp(model, p, leg, limits, grid) for leg in legs]
        return path_cycle(model, p, list(zip(legs, profiles)))
    return plan
