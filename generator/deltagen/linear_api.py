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
from types import ModuleType

import numpy as np
from numpy.typing import ArrayLike

from .api import ARM_ANGLES_RAD, Array, checked_call, emitted_kernel_names
from .checking.runtime import check_model_name, family_of, generated_model
from .description.linear_params import LinearRobotParams, load_linear_robot
from .status import SINGULAR, UNREACHABLE


@dataclass(frozen=True)
class LinearDelta:
    """A linear Delta: validated parameters (SI units) and its emitted kernels.

    params: the nine parameters (``LinearRobotParams``).  module: the emitted
    NumPy module of the linear family in generated/python (``delta_linear_model``).
    """

    params: LinearRobotParams
    module: str = "delta_linear_model"

    def __post_init__(self) -> None:
        if not isinstance(self.params, LinearRobotParams):
            raise TypeError(f"LinearDelta.params = {self.params!r}: must be a LinearRobotParams")
        try:
            check_model_name(self.module)
        except (ValueError, FileNotFoundError) as exc:
            raise ValueError(f"LinearDelta.module: {exc}") from None
        if family_of(self.kernels) != "linear":
            raise ValueError(f"LinearDelta.module = {self.module!r}: not a linear Delta's "
                             "kernels (its PARAMS are another family's)")

    @classmethod
    def from_file(cls, path: str | Path, module: str = "delta_linear_model") -> "LinearDelta":
        """A linear Delta's robot file (TOML, ``family = "linear"``, table [params])."""
        return cls(load_linear_robot(path), module)

    @property
    def kernels(self) -> ModuleType:
        """The emitted NumPy module."""
        return generated_model(self.module)

    @property
    def p(self) -> tuple[float, ...]:
        return self.params.as_tuple()

    def _call(self, name: str, *args: ArrayLike):
        return checked_call(self.kernels, self.p, name, args, self._explain)

    def _explain(self, name: str, code: int, values: list[Array], takes_x: bool) -> str:
        if code == UNREACHABLE and name == "ik":
            rail, gap = rail_reach_gap(self.params, values[0])
            return f"plate position out of reach of rail {rail + 1} by {gap:.6g} m"
        if code == UNREACHABLE:
            return "the three forearm spheres do not meet: no assembly for these heights"
        if code == SINGULAR:
            return "singular state (see singularity_measures)"
        if not all(np.isfinite(v).all() for v in values):
            return "non-finite input"
        overflow = "the result overflows (inputs, or parameters, far outside the robot's scale)"
        if not takes_x:
            return overflow
        return (f"x does not close the loops with q (pass the x that fk gives for this q), "
                f"or {overflow}")

    def _x(self, q: ArrayLike, x: ArrayLike | None) -> ArrayLike:
        return self.fk(q) if x is None else x

    def ik(self, x: ArrayLike) -> Array:
        """Carriage heights (..., 3) m, each carriage above the plate, for plate positions x (m)."""
        return self._call("ik", x)

    def fk(self, q: ArrayLike) -> Array:
        """Plate positions (..., 3) m, the lower assembly, for carriage heights q (..., 3) m."""
        return self._call("fk", q)

    def jacobian(self, q: ArrayLike, x: ArrayLike | None = None) -> Array:
        """J (..., 3, 3), dimensionless, X-dot = J q-dot; x defaults to fk(q)."""
        return self._call("jacobian", q, self._x(q, x))

    def jacobian_inverse(self, q: ArrayLike, x: ArrayLike | None = None) -> Array:
        """J^-1 (..., 3, 3), dimensionless; x defaults to fk(q)."""
        return self._call("jacobian_inverse", q, self._x(q, x))

    def singularity_measures(self, q: ArrayLike, x: ArrayLike | None = None) -> Array:
        """(..., 3): the cosine between forearm and rail (type 1, min over the chains),
        |det S| / l_b^3 (type 2) and 1/cond_F(J)."""
        return self._call("singularity_measures", q, self._x(q, x))

    def jdot_qdot(self, q: ArrayLike, qd: ArrayLike, x: ArrayLike | None = None) -> Array:
        """J-dot q-dot (..., 3) m/s^2 for q (m), qd (m/s)."""
        return self._call("jdot_qdot", q, self._x(q, x), qd)

    def mass_matrix(self, q: ArrayLike, x: ArrayLike | None = None) -> Array:
        """M (..., 3, 3) kg."""
        return self._call("mass_matrix", q, self._x(q, x))

    def coriolis(self, q: ArrayLike, qd: ArrayLike, x: ArrayLike | None = None) -> Array:
        """c = C(q, qd) qd (..., 3) N."""
        return self._call("coriolis", q, self._x(q, x), qd)

    def coriolis_matrix(self, q: ArrayLike, qd: ArrayLike, x: ArrayLike | None = None) -> Array:
        """Christoffel C(q, qd) (..., 3, 3) N s/m."""
        return self._call("coriolis_matrix", q, self._x(q, x), qd)

    def gravity(self, q: ArrayLike, x: ArrayLike | None = None) -> Array:
        """Holding forces g (..., 3) N along the rails."""
        return self._call("gravity", q, self._x(q, x))

    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        """Rail forces tau (..., 3) N for q (m), qd (m/s), qdd (m/s^2)."""
        return self._call("inverse_dynamics", q, qd, qdd)

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike) -> Array:
        """Carriage accelerations (..., 3) m/s^2 for rail forces tau (N)."""
        return self._call("forward_dynamics", q, qd, tau)

    def control_terms(self, q: ArrayLike, qd: ArrayLike) -> tuple[Array, ...]:
        """(x m, J, M kg, c N, g N) at q (m), qd (m/s), x = fk(q) inside."""
        return self._call("control_terms", q, qd)

    def forearm_force(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        """Axial force of each forearm (..., 3) N, tension positive."""
        return self._call("forearm_force", q, qd, qdd)

    def regressor(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike) -> Array:
        """Y (..., 3, 2) with tau = Y (m_c, m_nt)."""
        return self._call("regressor", q, qd, qdd)

    def inverse_dynamics_derivatives(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike
                                     ) -> Array:
        """D (..., 3, 3, 3), D[..., k, i, j] = d tau_i / d s_k,j, s = (q, qd, qdd):
        [0] N/m, [1] N s/m, [2] = M kg."""
        return self._call("inverse_dynamics_derivatives", q, qd, qdd)

    def forward_dynamics_derivatives(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike
                                     ) -> Array:
        """D (..., 3, 3, 3), D[..., k, i, j] = d qdd_i / d s_k,j, s = (q, qd, tau):
        [0] 1/s^2, [1] 1/s, [2] = M^-1 1/kg."""
        return self._call("forward_dynamics_derivatives", q, qd, tau)

    base_parameter_names = ("m_c", "m_nt")

    def base_parameters(self) -> Array:
        """pi = (m_c, m_nt) (kg): m_c = m_carriage + r m_forearm, m_nt = m_plate +
        m_payload + 3 (1 - r) m_forearm; ``regressor(q, qd, qdd) @ pi`` is tau."""
        v, r = self.params, self.params.r_forearm
        return np.array([v.m_carriage + r * v.m_forearm,
                         v.m_plate + v.m_payload + 3.0 * (1.0 - r) * v.m_forearm])

    def kernel_names(self) -> tuple[str, ...]:
        """The kernels of the emitted module, each a method of the same name."""
        return emitted_kernel_names(self.kernels)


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
