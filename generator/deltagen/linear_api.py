"""The linear Delta (three vertical rails) behind the same friendly layer as ``Delta``.

``LinearDelta`` holds validated ``LinearRobotParams`` and the emitted module
``delta_linear_model``; its methods take and return NumPy arrays (broadcast
over leading axes) and raise a DeltaError naming the kernel, the state and the
reason where the raw kernels would put NaN:

    >>> robot = LinearDelta(LinearRobotParams(0.2, 0.04, 0.3, 0.3, 0.1, 0.05, 0.4, 2/3, 9.81))
    >>> q = robot.ik([0.0, 0.0, 0.1])           # carriage heights (m), above the plate
    >>> robot.ik([0.5, 0.0, 0.1])               # raises UnreachableError (rail 1 too far)

Units: q in m (height of each carriage's joint pair above z = 0), q-dot in
m/s, q-ddot in m/s^2, tau in N along the rails (positive up), M in kg.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .api import ARM_ANGLES_RAD, Array, KernelMethods
from .description.linear_params import LinearRobotParams, load_linear_preset, load_linear_robot


@dataclass(frozen=True)
class LinearDelta(KernelMethods):
    """A linear Delta: validated parameters (SI units) and its emitted kernels.

    params: the nine parameters (``LinearRobotParams``).  module: the emitted
    NumPy module of the linear family in generated/python (``delta_linear_model``).
    """

    params: LinearRobotParams
    module: str = "delta_linear_model"
    COORDINATES = "heights"

    PARAMS_TYPE = LinearRobotParams
    FAMILY = "linear"
    FAMILY_LABEL = "linear Delta"

    @classmethod
    def from_file(cls, path: str | Path, module: str = "delta_linear_model") -> "LinearDelta":
        """A linear Delta's robot file (TOML, ``family = "linear"``, table [params])."""
        return cls(load_linear_robot(path), module)

    @classmethod
    def from_preset(cls, name: str, module: str = "delta_linear_model") -> "LinearDelta":
        """A linear preset of robots/ (``preset_names("linear")`` lists them)."""
        return cls(load_linear_preset(name), module)

    def _reach_message(self, x: Array) -> str:
        rail, gap = rail_reach_gap(self.params, x)
        return f"plate position out of reach of rail {rail + 1} by {gap:.6g} m"

    base_parameter_names = ("m_c", "m_nt")

    def base_parameters(self) -> Array:
        """pi = (m_c, m_nt) (kg): m_c = m_carriage + r m_forearm, m_nt = m_plate +
        m_payload + 3 (1 - r) m_forearm; ``regressor(q, qd, qdd) @ pi`` is tau."""
        v, r = self.params, self.params.r_forearm
        return np.array([v.m_carriage + r * v.m_forearm,
                         v.m_plate + v.m_payload + 3.0 * (1.0 - r) * v.m_forearm])


def rail_reach_gap(params: LinearRobotParams, x: Array) -> tuple[int, float]:
    """The rail that cannot reach plate position x, and by how much (m): the largest
    of d_i - l_b, d_i the horizontal distance from B_i to rail i."""
    gaps = []
    for phi in ARM_ANGLES_RAD:
        c, s = np.cos(phi), np.sin(phi)
        with np.errstate(all="ignore"):
            u = c * x[0] + s * x[1] - (params.r_a - params.r_b)
            v = -s * x[0] + c * x[1]
            gaps.append(float(np.hypot(u, v) - params.l_b))
    rail = int(np.argmax(gaps))
    return rail, gaps[rail]
