"""The robot descriptions of the Delta family (family.RobotDescription).

* ``ROTARY``: the rotary Delta of docs/model.md (revolute arms,
  C_i = Rz(phi_i)[r_a + l_a cos q_i, 0, -l_a sin q_i]^T, q in rad).
* ``LINEAR``: three vertical rails (prismatic carriages,
  C_i = Rz(phi_i)[r_a, 0, q_i]^T, q in m; linear_chain.py).
"""

from __future__ import annotations

import sympy as sp

from ..description import paramset
from ..description.linear_params import LINEAR as LINEAR_PARAMETER_SET
from . import dynamics, geometry, kinematics, linear_chain
from .family import PRISMATIC_UNITS, REVOLUTE_UNITS, RobotDescription
from .program import Program
from .symbols import LINEAR_PARAMS, PARAMS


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
