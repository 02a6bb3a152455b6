"""Robot descriptions: what the derivation needs to know about a member of the Delta family.

Every member shares the frame {R}, the chain angles phi_i = 0, 120, 240 deg,
the plate point B_i = X + Rz(phi_i)[r_b, 0, 0]^T and the closure
||B_i - C_i|| = l_b.  Only the actuated point C_i(q_i) of each chain, the
parameters, the units of q and tau, the IK of one chain, the scales of the
checks and the bodies' energies differ.  ``RobotDescription`` holds them;
kinematics.py, dynamics.py and lagrange.py derive everything else from it.

The descriptions themselves are in descriptions.py (``ROTARY``, ``LINEAR``).
``LumpedMasses`` is the lumped-mass model's part of a description: the masses
the chains and the plate carry.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import sympy as sp

from ..description import paramset
from .program import Check, Program
from .symbols import ARM_ANGLES, PARAMS, Params, rot_z


@dataclass(frozen=True)
class JointUnits:
    """Units and words of the joint space: q, its rates, tau and the matrices built on them."""

    q: str
    qd: str
    qdd: str
    tau: str
    jacobian: str
    jacobian_inverse: str
    mass: str
    coriolis_matrix: str
    joints: str
    actuators: str


REVOLUTE_UNITS = JointUnits("rad", "rad/s", "rad/s^2", "N m", "m/rad", "rad/m", "kg m^2",
                            "N m s", "joint angles", "motor torques")
PRISMATIC_UNITS = JointUnits("m", "m/s", "m/s^2", "N", "1", "1", "kg", "N s/m",
                             "carriage heights", "carriage forces along the rails, positive up")

def arm_height(qi: sp.Expr) -> sp.Expr:
    """Height of a rotary arm's point at unit distance from its axis: -sin q_i."""
    return -sp.sin(qi)


@dataclass(frozen=True)
class LumpedMasses:
    """m_nt (kg), m_b r_Gb (kg m) and I_b (kg m^2) of Codourey section 4.2 (eq. 16-18).

    The chain of joint i weighs V_i = mb_rgb g height(q_i) and has the kinetic
    energy i_b q-dot_i^2 / 2.  Rotary arm: height = -sin q_i (``arm_height``).
    Prismatic carriage: mb_rgb = i_b = the carriage's lumped mass (kg) and
    height = q_i (m).
    """

    m_nt: sp.Expr
    mb_rgb: sp.Expr
    i_b: sp.Expr
    height: Callable[[sp.Expr], sp.Expr] = arm_height


#: IK of the three chains: q (3,) at the plate position x, and its checks.
ChainIK = Callable[[Program, sp.Matrix], tuple[sp.Matrix, list[Check]]]


@dataclass(frozen=True, eq=False)
class RobotDescription:
    """One member of the Delta family, as the derivation takes it.

    name: "rotary" or "linear".  parameters: the parameter set (names, rules,
    C struct).  params: its SymPy symbols.  joint: "revolute" or "prismatic".
    units: the joint space's units.  actuated_point(i, q_i): C_i (3,), the
    centre of chain i's upper joint pair.  centre_program(prog, i, q_i): the
    sphere centre P_i = C_i - Rz(phi_i)[r_b, 0, 0]^T as program symbols.
    serial_scale: the scale of s_i . b_i (the type-1 measure is
    |s_i . b_i| / serial_scale: l_a l_b for an arm, l_b for a rail, where
    |b_i| = 1).  centre_scale: the scale of the sphere centres' coordinates,
    which sets fk's round-off checks.  inverse_kinematics: the IK of the three
    chains with its checks.  lumped_masses(prog): the lumped-mass model's
    masses (``LumpedMasses``).  The ``*_text`` fields spell the scales in
    the checks' documentation.
    """

    name: str
    parameters: paramset.ParameterSet
    params: Params
    joint: str
    units: JointUnits
    actuated_point: Callable[[int, sp.Expr], sp.Matrix]
    centre_program: Callable[[Program, int, sp.Expr], sp.Matrix]
    serial_scale: sp.Expr
    serial_scale_text: str
    centre_scale: sp.Expr
    centre_scale_text: str
    inverse_kinematics: ChainIK
    lumped_masses: Callable[[Program], LumpedMasses]

    def __post_init__(self) -> None:
        if self.joint not in ("revolute", "prismatic"):
            raise ValueError(f"{self.name}: joint = {self.joint!r}, expected revolute or prismatic")
        if self.params.names != self.parameters.names:
            raise ValueError(f"{self.name}: parameter symbols {self.params.names} differ from "
                             f"the parameter set {self.parameters.names}")

    def sphere_centre(self, i: int, qi: sp.Expr) -> sp.Matrix:
        """P_i = C_i - Rz(phi_i)[r_b, 0, 0]^T, raw SymPy (3,): the plate centre lies on the
        sphere of radius l_b about it."""
        return self.actuated_point(i, qi) - rot_z(ARM_ANGLES[i]) * sp.Matrix([PARAMS.r_b, 0, 0])
