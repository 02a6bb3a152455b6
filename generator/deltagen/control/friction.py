"""Joint friction of the plant and of the controllers' feedforward.

Per joint, on the velocity v of the side the friction acts on (the joint in the
rigid plant, the motor side in the two-mass plant):

    tau_f(v) = f_v v + (f_c + f_s exp(-(v / v_s)^2)) tanh(v / v_eps)      (N m)

viscous f_v (N m s/rad), Coulomb f_c (N m), Stribeck f_s (N m, the breakaway
torque f_c + f_s at rest, decaying over v_s rad/s).  The sign is the smooth
tanh(v / v_eps), not an event-handled discontinuity: the right-hand side stays
Lipschitz, so fixed-step RK4 keeps its order, at the price of a stiff slope
(f_c + f_s) / v_eps through zero velocity (``FrictionConfig.slope``; the plant
refuses an RK4 step that this slope would make unstable) and of creep instead
of true sticking below about v_eps.  It dissipates: v tau_f(v) >= 0 for every v.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import check_positive


def _non_negative(obj: object, name: str, unit: str) -> None:
    value = getattr(obj, name)
    if not (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value) and value >= 0.0):
        raise ValueError(f"{type(obj).__name__}.{name} = {value!r} {unit}: must be finite "
                         "and >= 0")


@dataclass(frozen=True)
class FrictionConfig:
    """The same friction on every joint (SI units; all zero: no friction).

    viscous f_v (N m s/rad), coulomb f_c (N m), stribeck f_s (N m),
    stribeck_velocity v_s (rad/s), smoothing v_eps (rad/s) of the sign.
    """

    viscous: float = 0.0
    coulomb: float = 0.0
    stribeck: float = 0.0
    stribeck_velocity: float = 0.05
    smoothing: float = 0.01

    def __post_init__(self) -> None:
        for name, unit in (("viscous", "N m s/rad"), ("coulomb", "N m"), ("stribeck", "N m")):
            _non_negative(self, name, unit)
        check_positive(self, "stribeck_velocity", "smoothing", unit="rad/s")

    @property
    def active(self) -> bool:
        """True when any coefficient is nonzero."""
        return self.viscous > 0.0 or self.coulomb > 0.0 or self.stribeck > 0.0

    @property
    def slope(self) -> float:
        """Largest d tau_f / d v (N m s/rad): f_v + (f_c + f_s) / v_eps at v = 0
        (the Stribeck decay only lowers it)."""
        return self.viscous + (self.coulomb + self.stribeck) / self.smoothing

    def torque(self, v: np.ndarray) -> np.ndarray:
        """tau_f(v) of the module docstring, same shape as v (N m)."""
        v = np.asarray(v, dtype=float)
        level = self.coulomb
        if self.stribeck > 0.0:
            level = level + self.stribeck * np.exp(-(v / self.stribeck_velocity) ** 2)
        return self.viscous * v + level * np.tanh(v / self.smoothing)
