"""SymPy symbols of the Delta models: the parameters of each family and the state vectors.

All symbols are real.  Parameter symbols carry the names of the family's
parameter set (``PARAM_NAMES`` for the rotary Delta, ``LINEAR_PARAM_NAMES``
for the linear one), so the derivation reads like docs/model.md; a name
shared by two families (r_a, r_b, l_b, ...) is the same symbol in both.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..description.linear_params import LINEAR_PARAM_NAMES
from ..description.params import PARAM_NAMES


def vector(name: str, n: int = 3) -> sp.Matrix:
    """Column of real symbols ``name0 .. name{n-1}``."""
    return sp.Matrix([sp.Symbol(f"{name}{k}", real=True) for k in range(n)])


@dataclass(frozen=True, eq=False)
class Params:
    """Parameter symbols of one family, in the order of ``names`` (``vec`` is p, (n,))."""

    names: tuple[str, ...]
    vec: sp.Matrix

    @classmethod
    def of(cls, names: tuple[str, ...]) -> "Params":
        """The real symbols named ``names``, in that order."""
        return cls(tuple(names), sp.Matrix([sp.Symbol(n, real=True) for n in names]))

    def __getattr__(self, name: str) -> sp.Symbol:
        if name in ("names", "vec"):
            raise AttributeError(name)
        try:
            return self.vec[self.names.index(name)]
        except ValueError:
            raise AttributeError(name) from None


PARAMS = Params.of(PARAM_NAMES)
LINEAR_PARAMS = Params.of(LINEAR_PARAM_NAMES)

# Arm angles phi_i = 0, 120, 240 degrees: exact cosines and sines.
ARM_ANGLES = (sp.Integer(0), 2 * sp.pi / 3, 4 * sp.pi / 3)


def rot_z(phi: sp.Expr) -> sp.Matrix:
    """Rotation about z by phi (Codourey eq. 1), exact for the arm angles."""
    c, s = sp.cos(phi), sp.sin(phi)
    return sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])


# State vectors (rad, rad/s, rad/s^2, m, m/s, N m).
Q = vector("q")
QD = vector("qd")
QDD = vector("qdd")
X = vector("x")
XD = vector("xd")
TAU = vector("tau")
