"""The four-axis Delta (a fourth motor turning the flange) behind the friendly layer.

``FourAxisDelta`` holds validated ``FourAxisRobotParams`` and the emitted module
``delta4_model``; its methods are those of ``KernelMethods`` with 4-vectors and
4x4 matrices, and raise a DeltaError naming the kernel, the state and the
reason where the raw kernels would put NaN:

    >>> robot = FourAxisDelta.from_preset("irb360_like_4axis")
    >>> q = robot.ik([0.0, 0.0, -1.0, 0.3])     # (q1, q2, q3) rad, elbows out; q4 = psi
    >>> robot.ik([0.0, 0.0, -5.0, 0.0])         # raises UnreachableError (arm 1 too short)

States: q = (q1, q2, q3, q4) rad, x = (X (m), psi (rad)) with psi = q4 (the
flange turns with motor 4); tau = (tau1..tau4) N m.  Beyond the rotary
refusals the kernels refuse three states, and the errors say which: the plate
joint at the shaft's base joint (SINGULAR, L < 1e-6 l_b, L = |X - B_s|), the
telescope apart (UNREACHABLE, L > l_shaft_upper + l_shaft_lower), and a psi that
does not go with q4 (BAD_INPUT, |psi - q4| > 1e-6 (1 + |q4|)).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .api import Array, KernelMethods, ik_reach_gap
from .checking.runtime import generated_model
from .description.four_axis_params import FourAxisRobotParams, load_four_axis_robot
from .description.params import RobotParams, preset_path
from .status import BAD_INPUT, SINGULAR, UNREACHABLE

#: The kernels' thresholds (docs/four-axis-delta.md): the shaft's singularity L < TOL_SHAFT
#: l_b, and the closure |psi - q4| <= TOL_PSI (1 + |q4|).
TOL_SHAFT = 1e-6
TOL_PSI = 1e-6


@dataclass(frozen=True)
class FourAxisDelta(KernelMethods):
    """A four-axis Delta: validated parameters (SI units) and its emitted kernels.

    params: the nineteen parameters (``FourAxisRobotParams``).  module: an emitted
    NumPy module of the four-axis family in generated/python (``delta4_model``).
    Methods: ``KernelMethods`` on 4-vectors and 4x4 matrices (derivative kernels
    (..., 3, 4, 4)); ``forearm_force`` stays (..., 3).  No identification
    regressor is emitted for this family.
    """

    params: FourAxisRobotParams
    module: str = "delta4_model"

    PARAMS_TYPE = FourAxisRobotParams
    FAMILY = "four_axis"
    FAMILY_LABEL = "four-axis Delta"

    @classmethod
    def from_file(cls, path: str | Path, module: str = "delta4_model") -> "FourAxisDelta":
        """A four-axis Delta's robot file (TOML, ``family = "four_axis"``, table [params])."""
        return cls(load_four_axis_robot(path), module)

    @classmethod
    def from_preset(cls, name: str, module: str = "delta4_model") -> "FourAxisDelta":
        """A four-axis preset of robots/ (``preset_names("four_axis")`` lists them)."""
        return cls(load_four_axis_robot(preset_path(name, "four_axis")), module)

    @property
    def rotary_params(self) -> RobotParams:
        """The rotary twelve (the arms, forearms and plate without the fourth axis)."""
        return RobotParams(*self.params.as_tuple()[:12])

    def regressor(self, q, qd, qdd) -> Array:
        raise NotImplementedError(f"FourAxisDelta.regressor: {self.module} emits no "
                                  "identification regressor (the shaft's energies are not "
                                  "linear in the tubes' lengths)")

    def _reach_message(self, x: Array) -> str:
        arm, gap = ik_reach_gap(self.rotary_params, x[:3])
        by = f"by {gap:.6g} m" if np.isfinite(gap) else "by more than a float holds"
        return f"plate position out of reach of arm {arm + 1} {by}"

    def _plate(self, name: str, values: list[Array], takes_x: bool) -> Array:
        """X (3,) of the failing state: the x handed in, else the rotary fk of q."""
        if name == "ik" or takes_x:
            return values[0 if name == "ik" else 1][:3]
        with np.errstate(all="ignore"):
            return generated_model("delta_model").fk(self.rotary_params.as_tuple(),
                                                     values[0][:3])

    def _explain(self, name: str, code: int, values: list[Array], takes_x: bool) -> str:
        v = self.params
        finite = all(np.isfinite(a).all() for a in values)
        plate = self._plate(name, values, takes_x) if finite else np.full(3, np.nan)
        length = float(np.linalg.norm(plate - np.array([0.0, 0.0, v.h_shaft])))
        reach = v.l_shaft_upper + v.l_shaft_lower
        if code == UNREACHABLE and name == "ik" and finite:
            arm, gap = ik_reach_gap(self.rotary_params, plate)
            if gap > 0 or length <= reach:
                return self._reach_message(values[0])
        if code == UNREACHABLE and length > reach:
            return (f"the shaft's telescope would come apart: the plate centre is "
                    f"L = {length:.6g} m from the shaft's base joint (0, 0, {v.h_shaft:g}), "
                    f"beyond l_shaft_upper + l_shaft_lower = {reach:.6g} m")
        if code == SINGULAR and length < TOL_SHAFT * v.l_b:
            return (f"the shaft's singularity: the plate centre is L = {length:.3g} m from "
                    f"the shaft's base joint (0, 0, {v.h_shaft:g}), below {TOL_SHAFT:g} l_b, "
                    "where the shaft's direction is undefined")
        if code == BAD_INPUT and finite and takes_x:
            q4, psi = float(values[0][3]), float(values[1][3])
            if abs(psi - q4) > TOL_PSI * (1.0 + abs(q4)):
                return (f"psi = {psi:.9g} rad does not match q4 = {q4:.9g} rad (the flange "
                        "turns with motor 4: psi = q4; pass the x that fk gives for this q)")
        return super()._explain(name, code, values, takes_x)
