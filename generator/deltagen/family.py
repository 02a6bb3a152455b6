"""Robot descriptions: what the derivation needs to know about a member of the Delta family.

Every member shares the frame {R}, the chain angles phi_i = 0, 120, 240 deg,
the plate point B_i = X + Rz(phi_i)[r_b, 0, 0]^T and the closure
||B_i - C_i|| = l_b.  Only the actuated point C_i(q_i) of each chain, the
parameters, the units of q and tau, the IK of one chain, the scales of the
checks and the bodies' energies differ.  ``RobotDescription`` holds them;
kinematics.py, dynamics.py and lagrange.py derive everything else from it.

* ``ROTARY``: the rotary Delta of docs/model.md (revolute arms,
  C_i = Rz(phi_i)[r_a + l_a cos q_i, 0, -l_a sin q_i]^T, q in rad).
* ``LINEAR``: three vertical rails (prismatic carriages,
  C_i = Rz(phi_i)[r_a, 0, q_i]^T, q in m; linear_chain.py).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import sympy as sp

from . import dynamics, geometry, kinematics, linear_chain, paramset
from .linear_params import LINEAR as LINEAR_PARAMETER_SET
from .program import Check, Program
from .symbols import ARM_ANGLES, LINEAR_PARAMS, PARAMS, Params, rot_z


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
    masses (dynamics.LumpedMasses).  The ``*_text`` fields spell the scales in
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
    lumped_masses: Callable[[Program], dynamics.LumpedMasses]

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


def _rotary_centre(prog: Program, i: int, qi: sp.Expr) -> sp.Matrix:
    """P_i of an arm with its radial distance R + l_a cos q_i kept as symbol rho_i."""
    p = PARAMS
    radial = prog.define(f"rho{i}", p.r_a - p.r_b + p.l_a * sp.cos(qi))
    return prog.define_matrix(f"P{i}", geometry.sphere_centre(i, qi, radial))


ROTARY = RobotDescription(
    name="rotary", parameters=paramset.ROTARY, params=PARAMS, joint="revolute",
    units=REVOLUTE_UNITS, actuated_point=geometry.elbow, centre_program=_rotary_centre,
    serial_scale=PARAMS.l_a * PARAMS.l_b, serial_scale_text="l_a l_b",
    centre_scale=sp.Abs(PARAMS.r_a - PARAMS.r_b) + PARAMS.l_a,
    centre_scale_text="|r_a - r_b| + l_a",
    inverse_kinematics=kinematics.inverse_kinematics, lumped_masses=dynamics.lumped_masses)

LINEAR = RobotDescription(
    name="linear", parameters=LINEAR_PARAMETER_SET, params=LINEAR_PARAMS, joint="prismatic",
    units=PRISMATIC_UNITS, actuated_point=linear_chain.carriage,
    centre_program=linear_chain.centre_program,
    serial_scale=LINEAR_PARAMS.l_b, serial_scale_text="l_b",
    # the centres' z differ by at most 2 l_b where the spheres meet; radially they sit at |R|
    centre_scale=sp.Abs(LINEAR_PARAMS.r_a - LINEAR_PARAMS.r_b) + LINEAR_PARAMS.l_b,
    centre_scale_text="|r_a - r_b| + l_b",
    inverse_kinematics=linear_chain.inverse_kinematics,
    lumped_masses=linear_chain.lumped_masses)

FAMILIES: dict[str, RobotDescription] = {"rotary": ROTARY, "linear": LINEAR}
