"""The cycle-time problem of one robot: the rating cycle (or a user path) there and
back, time-optimal along the fixed path (``topp``) and over a free path (``ocp``),
each returned as a sampled trajectory of one whole cycle.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from types import ModuleType

import numpy as np

from ..control.experiments import benchmark_cycle
from ..description.limits import MotorLimits
from ..description.params import RobotParams
from ..checking.runtime import generated_model
from .ocp import PHASE_INTERVALS, Clearance, LegSolution, sample_solution, solve_leg
from .path import PlatePath, rating_leg, spline_path
from .topp import InfeasiblePathError, Profile, topp
from .trajectory import DT_MAX, Trajectory, path_cycle, sample_times

#: The models whose CasADi Functions the free-path problem can build, by module name.
CASADI_MODELS = ("delta_model", "delta_rod_model")


@dataclass(frozen=True)
class CycleSetup:
    """What to solve: the robot (its m_payload is the payload), its limits, the
    emitted model module, the user path's plate points (None: the rating cycle),
    the TOPP grid and the OCP phase intervals and iteration limit; free: whether to
    solve the free-path problem at all."""

    robot: RobotParams
    limits: MotorLimits
    model: str = "delta_model"
    points: np.ndarray | None = None
    grid: int = 1000
    phases: tuple[int, int, int] = PHASE_INTERVALS
    max_iter: int = 200
    free: bool = True


@dataclass
class CycleResult:
    """Legs (pick -> place, place -> pick), their fixed-path profiles and free-path
    solutions, the clearance rule, and both cycles sampled; the path's scale factor
    against the 305 mm cycle (1 for a user path)."""

    setup: CycleSetup
    legs: tuple[PlatePath, PlatePath]
    profiles: tuple[Profile, Profile]
    clearance: Clearance
    fixed: Trajectory
    scale: float = 1.0
    solutions: tuple[LegSolution, ...] = ()
    free: Trajectory | None = None
    timings: dict = field(default_factory=dict)
    plant_check: dict = field(default_factory=dict)

    def path_points(self, per_leg: int = 200) -> np.ndarray:
        """The fixed path of one whole cycle, pick -> place -> pick, (2 per_leg + 1, 3)."""
        out = [leg.evaluate(np.linspace(0.0, leg.length, per_leg + 1))[0] for leg in self.legs]
        return np.concatenate([out[0], out[1][1:]])


def cycle_legs(model: ModuleType, setup: CycleSetup):
    """(leg, clearance, scale): the rating leg on the robot's usable disc (shrunk as
    ``benchmark_cycle`` does when 305 mm do not fit), or the spline through the
    user's points; the clearance rule scales with the cycle."""
    if setup.points is not None:
        leg = spline_path(setup.points)
        return leg, Clearance(setup.points[0], setup.points[-1]), 1.0
    pp, scale = benchmark_cycle(model, setup.robot, 1.0)
    pick = np.asarray(pp.centre) - np.array([pp.width / 2, 0.0, 0.0])
    leg = rating_leg(pick, 0.0, pp.width, pp.height)
    return leg, Clearance(pick, pick + np.array([pp.width, 0.0, 0.0]), pp.height,
                          pp.height / 2), scale


def casadi_functions(module: str) -> dict:
    """The CasADi Functions of the emitted model ``module`` (derived afresh, ~2-5 s)."""
    from ..lowering import derivatives
    from ..specs import kernels
    from ..specs import energy_kernels

    builders = {"delta_model": kernels.lumped_model, "delta_rod_model": energy_kernels.rod_model}
    if module not in builders:
        raise ValueError(f"--model {module!r}: the free-path problem has CasADi Functions for "
                         f"{', '.join(CASADI_MODELS)} only")
    return derivatives.casadi_functions(builders[module]())


def free_cycle(model, p, sols, dt_max: float = DT_MAX) -> Trajectory:
    """The free-path legs ``sols`` one after the other, sampled at <= dt_max; tau from
    the model's inverse dynamics; an error where fk finds no plate position."""
    total = sum(s.time for s in sols)
    t = sample_times(total, dt_max)
    first = t <= sols[0].time
    parts = [sample_solution(model, p, sols[0], t[first]),
             sample_solution(model, p, sols[1], t[~first] - sols[0].time)]
    x, q, qd, qdd = (np.concatenate(c) for c in zip(*parts))
    if not np.all(np.isfinite(x)):
        raise InfeasiblePathError("the free path leaves the workspace (fk has no solution)")
    return Trajectory(t, x, q, qd, qdd, model.inverse_dynamics(p, q, qd, qdd))


def solve_cycle(setup: CycleSetup, clock=None) -> CycleResult:
    """Both problems for ``setup``; ``clock`` (e.g. time.perf_counter) times the stages."""
    clock = clock or (lambda: 0.0)
    model = generated_model(setup.model)
    p = setup.robot.as_tuple()
    leg, clearance, scale = cycle_legs(model, setup)
    legs = (leg, leg.reversed())
    t0 = clock()
    profiles = tuple(topp(model, p, g, setup.limits, setup.grid) for g in legs)
    res = CycleResult(setup, legs, profiles, clearance, path_cycle(model, p, list(zip(legs, profiles))),
                      scale)
    res.timings["fixed_path_s"] = clock() - t0
    if not setup.free:
        return res
    t0 = clock()
    fns = casadi_functions(setup.model)
    res.timings["casadi_functions_s"] = clock() - t0
    back = replace(clearance, pick=clearance.place, place=clearance.pick)
    res.solutions = tuple(solve_leg(fns, model, p, c, g, prof, setup.limits, setup.phases,
                                    setup.max_iter)
                          for c, g, prof in zip((clearance, back), legs, profiles))
    res.timings["free_path_s"] = clock() - t0
    res.free = free_cycle(model, p, res.solutions)
    return res


def free_planner(res: CycleResult, functions: dict):
    """``plan`` of the free path for ``verify.plant_margin``: the OCP of both legs of
    ``res`` again, started from its fixed-path profiles, under the limits given."""
    model = generated_model(res.setup.model)
    p = res.setup.robot.as_tuple()
    back = replace(res.clearance, pick=res.clearance.place, place=res.clearance.pick)

    def plan(limits: MotorLimits) -> Trajectory:
        sols = [solve_leg(functions, model, p, c, g, prof, limits, res.setup.phases,
                          res.setup.max_iter)
                for c, g, prof in zip((res.clearance, back), res.legs, res.profiles)]
        return free_cycle(model, p, sols)
    return plan
