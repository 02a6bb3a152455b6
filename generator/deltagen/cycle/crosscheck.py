"""A second solution of the fixed-path problem with the ``toppra`` library
(optional extra ``cycle``): the joint path q(s) sampled through the kernels and
interpolated by toppra's cubic spline, toppra's own joint-torque constraint
calling the model's inverse dynamics point by point, and its own LP solver.
Only the limits and the sampled q(s) are shared with ``topp``.
"""

from __future__ import annotations

from types import ModuleType

import numpy as np

from ..description.limits import MotorLimits
from .path import PlatePath
from .topp import joint_path, path_grid


def toppra_time(model: ModuleType, p, path: PlatePath, limits: MotorLimits,
                n: int = 1000, samples: int | None = None) -> float:
    """Rest-to-rest time (s) along ``path`` by toppra's TOPP-RA on n grid segments
    (interpolation scheme), q(s) a cubic spline through ``samples`` + 1 points
    (default 2 n)."""
    import toppra as ta  # optional extra: pip install deltagen[cycle]
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    ta.setup_logging("WARNING")
    ss = path_grid(path, samples or 2 * n)
    _, q, _, _ = joint_path(model, p, path, ss)
    spline = ta.SplineInterpolator(ss, q)
    vlim = np.stack([-np.asarray(limits.qd_max), np.asarray(limits.qd_max)], 1)
    tlim = np.stack([-np.asarray(limits.tau_max), np.asarray(limits.tau_max)], 1)

    def inv_dyn(q_, qd_, qdd_):
        return model.inverse_dynamics(p, q_, qd_, qdd_)

    scheme = constraint.DiscretizationType.Interpolation
    cons = [constraint.JointVelocityConstraint(vlim),
            constraint.JointTorqueConstraint(inv_dyn, tlim, np.zeros(3),
                                             discretization_scheme=scheme)]
    grid = np.linspace(0.0, path.length, n + 1)
    instance = algo.TOPPRA(cons, spline, gridpoints=grid, parametrizer="ParametrizeConstAccel")
    sd = instance.compute_parameterization(0.0, 0.0)[1]
    if sd is None:
        raise ValueError("toppra found no feasible parameterisation")
    return float(np.sum(2.0 * np.diff(grid) / (sd[:-1] + sd[1:])))  # sd = s-dot
