"""SymPy symbols of the Delta model: the twelve parameters and the state vectors.

All symbols are real.  Parameter symbols carry the names of ``PARAM_NAMES`` so
the derivation reads like docs/model.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..description.params import PARAM_NAMES


def vector(name: str, n: int = 3) -> sp.Matrix:
    """Column of real symbols ``name0 .. name{n-1}``."""
    return sp.Matrix([sp.Symbol(f"{name}{k}", real=True) for k in range(n)])


@dataclass(frozen=True)
class Params:
    """Parameter symbols, in ``PARAM_NAMES`` order (``vec`` is the 12-vector p)."""

    vec: sp.Matrix

    def __getattr__(self, name: str) -> sp.Symbol:
        try:
            return self.vec[PARAM_NAMES.index(name)]
        except ValueError:
            raise AttributeError(name) from None


PARAMS = Params(sp.Matrix([sp.Symbol(n, real=True) for n in PARAM_NAMES]))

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
