"""Geometry of one kinematic chain (Codourey section 2, conventions "Frames and angles").

Arm i lives in {R_i} = Rz(phi_i) {R}.  With q_i = 0 the arm is horizontal and
points outward; q_i > 0 moves the elbow down.  Lengths in m, angles in rad.
"""

from __future__ import annotations

import sympy as sp

from .symbols import ARM_ANGLES, PARAMS, rot_z


def motor_axis(i: int) -> sp.Matrix:
    """A_i = Rz(phi_i) [r_a, 0, 0]^T, the point of arm i's motor axis in its plane (3,)."""
    return rot_z(ARM_ANGLES[i]) * sp.Matrix([PARAMS.r_a, 0, 0])


def elbow(i: int, qi: sp.Expr) -> sp.Matrix:
    """C_i = Rz(phi_i) [r_a + l_a cos q_i, 0, -l_a sin q_i]^T, elbow joint-pair centre (3,)."""
    p = PARAMS
    return rot_z(ARM_ANGLES[i]) * sp.Matrix(
        [p.r_a + p.l_a * sp.cos(qi), 0, -p.l_a * sp.sin(qi)])


def plate_joint(i: int, x: sp.Matrix) -> sp.Matrix:
    """B_i = X + Rz(phi_i) [r_b, 0, 0]^T, lower joint-pair centre of forearm i (3,)."""
    return x + rot_z(ARM_ANGLES[i]) * sp.Matrix([PARAMS.r_b, 0, 0])


def to_arm_frame(i: int, x: sp.Matrix) -> sp.Matrix:
    """(x_i, y_i, z_i) = Rz(-phi_i) X, a point in arm i's frame (3,)."""
    return rot_z(ARM_ANGLES[i]).T * x


def sphere_centre(i: int, qi: sp.Expr, radial: sp.Expr | None = None) -> sp.Matrix:
    """P_i = C_i - Rz(phi_i)[r_b, 0, 0]^T = Rz(phi_i)[R + l_a cos q_i, 0, -l_a sin q_i]^T (3,).

    The plate centre lies on the sphere of radius l_b about P_i (R = r_a - r_b,
    Codourey's reduction of the plate to a point).  ``radial`` may replace the
    radial distance R + l_a cos q_i by a symbol that holds it.
    """
    p = PARAMS
    if radial is None:
        radial = p.r_a - p.r_b + p.l_a * sp.cos(qi)
    return rot_z(ARM_ANGLES[i]) * sp.Matrix([radial, 0, -p.l_a * sp.sin(qi)])
