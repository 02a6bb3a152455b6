"""The chain of a linear Delta: a carriage on a vertical rail (docs/linear-delta.md).

Carriage i slides on rail i, the vertical line through Rz(phi_i)[r_a, 0, 0]^T;
its joint pair is at C_i = Rz(phi_i)[r_a, 0, q_i]^T, q_i the height (m) above
z = 0.  With R = r_a - r_b the plate reduces to a point on the sphere of
radius l_b about P_i = Rz(phi_i)[R, 0, q_i]^T, and the closure reads

    Phi_i = (z - q_i)^2 + d_i^2 - l_b^2 = 0,   d_i^2 = (x_i - R)^2 + y_i^2,

(x_i, y_i, z) = Rz(-phi_i) X, d_i the horizontal distance from B_i to the rail.
Lumped model: the carriage carries m_c = m_carriage + r m_forearm at height q_i,
the plate m_nt = m_plate + m_payload + 3 (1 - r) m_forearm.
"""

from __future__ import annotations

import sympy as sp

from . import geometry
from .family import LumpedMasses
from .program import SINGULAR, TOL, UNREACHABLE, Check, Program
from .symbols import ARM_ANGLES, LINEAR_PARAMS, Q, rot_z

P = LINEAR_PARAMS


def carriage(i: int, qi: sp.Expr) -> sp.Matrix:
    """C_i = Rz(phi_i) [r_a, 0, q_i]^T, carriage i's joint-pair centre (3,), m."""
    return rot_z(ARM_ANGLES[i]) * sp.Matrix([P.r_a, 0, qi])


def centre_program(prog: Program, i: int, qi: sp.Expr) -> sp.Matrix:
    """P_i = Rz(phi_i) [R, 0, q_i]^T as program symbols, R = r_a - r_b kept as rho_i (3,)."""
    radial = prog.define(f"rho{i}", P.r_a - P.r_b)
    return prog.define_matrix(f"P{i}", rot_z(ARM_ANGLES[i]) * sp.Matrix([radial, 0, qi]))


def inverse_kinematics(prog: Program, x: sp.Matrix) -> tuple[sp.Matrix, list[Check]]:
    """q_i = z + w_i, w_i = sqrt(l_b^2 - d_i^2): the carriage above the plate (3,), m.

    d_i^2 is formed in chain i's frame as (x_i - R)^2 + y_i^2 (no cancellation
    of large terms), and checked against the closure by SymPy.  Checks: the
    rail is within reach, d_i <= l_b (UNREACHABLE); the forearm is not within
    tol_reach of horizontal, measured against the round-off of w_i^2:
    w_i l_b >= tol_reach T_i, T_i = l_b^2 + d_i^2 + (|x| + |y| + |R|)^2 the size
    of the terms w_i^2 is formed from (SINGULAR: there the two roots z +- w_i
    merge, a type-1 singularity, and q carries ~ eps T_i / w_i); in single
    precision the same with tol_ik_reach.
    """
    q, disc, margin, float_margin = [], [], [], []
    radial = P.r_a - P.r_b
    for i in range(3):
        xi, yi, _ = geometry.to_arm_frame(i, x)
        u = prog.define(f"ik_u{i}", xi - radial)
        v = prog.define(f"ik_v{i}", yi)
        d2 = prog.define(f"ik_d2_{i}", u ** 2 + v ** 2)
        s_i = geometry.plate_joint(i, x) - carriage(i, Q[i])
        phi = s_i.dot(s_i) - P.l_b ** 2
        assert sp.expand((x[2] - Q[i]) ** 2 + (xi - radial) ** 2 + yi ** 2 - P.l_b ** 2
                         - phi) == 0, "the closure of a rail"
        w2 = prog.define(f"ik_w2_{i}", P.l_b ** 2 - d2)
        w = prog.define(f"ik_w{i}", sp.sqrt(w2))
        q.append(prog.define(f"ik_q{i}", x[2] + w))
        size = P.l_b ** 2 + d2 + (sp.Abs(x[0]) + sp.Abs(x[1]) + sp.Abs(radial)) ** 2
        disc.append(w2)
        margin.append(w2 * P.l_b ** 2 - TOL.reach ** 2 * size ** 2)
        float_margin.append(w2 * P.l_b ** 2 - TOL.ik_reach ** 2 * size ** 2)
    checks = [
        Check("reach", tuple(disc), 0.0, UNREACHABLE,
              "l_b^2 - d_i^2 >= 0 on every rail (the target is reachable)"),
        Check("reach_limit", tuple(margin), 0.0, SINGULAR,
              "off the reach limit, where the forearm is perpendicular to its rail (a type-1 "
              "singularity): w_i l_b >= tol_reach T_i, w_i = sqrt(l_b^2 - d_i^2), T_i = l_b^2 "
              "+ d_i^2 + (|x| + |y| + |r_a - r_b|)^2"),
        # single precision only (tol_ik_reach is None in double): q carries ~ eps l_b^2 / w
        Check("reach_margin", tuple(float_margin), 0.0, SINGULAR,
              "away from the reach limit, on the scale of single precision: w_i l_b >= "
              "tol_ik_reach T_i"),
    ]
    return sp.Matrix(q), checks


def lumped_masses(prog: Program) -> LumpedMasses:
    """m_nt = m_plate + m_payload + 3 (1 - r) m_forearm (kg) and the carriage's
    m_c = m_carriage + r m_forearm (kg), its kinetic energy m_c q-dot_i^2 / 2 and its
    weight m_c g q_i."""
    r = P.r_forearm
    m_nt = prog.define("m_nt", P.m_plate + P.m_payload + 3 * (1 - r) * P.m_forearm)
    m_c = prog.define("m_c", P.m_carriage + r * P.m_forearm)
    return LumpedMasses(m_nt=m_nt, mb_rgb=m_c, i_b=m_c, height=_rail_height)


def _rail_height(qi: sp.Expr) -> sp.Expr:
    """Height of the carriage's joint pair: q_i."""
    return qi
