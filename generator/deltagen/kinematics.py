"""Inverse and forward kinematics, J, J^-1, J-dot q-dot, all from the closure Phi(q, X) = 0.

Every function appends assignments to a ``Program`` and returns symbols.
Units: q in rad, X in m, J in m/rad, J^-1 in rad/m, J-dot q-dot in m/s^2.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from . import constraints
from .program import (BAD_INPUT, SINGULAR, UNREACHABLE, Check, Inverse3, Program,
                      Tolerances, inverse3, time_derivative)
from .symbols import PARAMS


def inverse_kinematics(prog: Program, x: sp.Matrix, tol: Tolerances = Tolerances()
                       ) -> tuple[sp.Matrix, list[Check]]:
    """Elbows-out IK: per arm A sin q + B cos q + C = 0 (conventions, thesis eq. 1.10).

    The root q = atan2(A, B) + acos(-C / rho), rho = sqrt(A^2 + B^2), wrapped to
    (-pi, pi], is evaluated as one atan2 of its sine and cosine scaled by rho^2
    (angle-addition formula):  sin q rho^2 = -A C + B w,  cos q rho^2 = -B C - A w,
    w = sqrt(A^2 + B^2 - C^2).  No tan(q/2) form, so no 0/0 where C = B
    (the singularity Codourey warns about in section 2).
    Returns q (3,) and the checks: real root (UNREACHABLE), plate point off the
    motor axis A = B = 0 (SINGULAR).
    """
    p = PARAMS
    q, disc, axis = [], [], []
    for i in range(3):
        a, b, c = (prog.define(f"ik_{n}{i}", e)
                   for n, e in zip("abc", constraints.trig_coefficients(i, x)))
        rho2 = prog.define(f"ik_rho2_{i}", a ** 2 + b ** 2)
        d = prog.define(f"ik_disc{i}", rho2 - c ** 2)
        w = prog.define(f"ik_w{i}", sp.sqrt(d))
        q.append(prog.define(f"ik_q{i}", sp.atan2(-a * c + b * w, -b * c - a * w)))
        disc.append(d)
        axis.append(rho2 / (4 * p.l_a ** 2 * p.l_b ** 2))
    checks = [
        Check("reach", tuple(disc), 0.0, UNREACHABLE,
              "A^2 + B^2 - C^2 >= 0 on every arm (the target is reachable)"),
        Check("motor_axis", tuple(axis), tol.singular ** 2, SINGULAR,
              "the plate point is not on an arm's motor axis (A = B = 0)"),
    ]
    return sp.Matrix(q), checks


def forward_kinematics(prog: Program, q: sp.Matrix, tol: Tolerances = Tolerances()
                       ) -> tuple[sp.Matrix, list[Check]]:
    """Plate position from q: the lower intersection of the three spheres (conventions).

    Sphere i has centre P_i(q) = X - (1/2) dPhi_i/dX and radius l_b.  With
    a = P_2 - P_1, b = P_3 - P_1, n = a x b, the circumcentre of the centres is
    P_1 + o, o = (|a|^2 (b x n) + |b|^2 (n x a)) / (2 |n|^2), and
    X = P_1 + o - sign(n_z) sqrt((l_b^2 - |o|^2) / |n|^2) n, the root with the
    smaller z.  No division by differences of heights, so no special case
    when the centres are level.  Returns X (3,) and the checks: the spheres meet
    (UNREACHABLE), the centres are not collinear (SINGULAR).
    """
    centres = [prog.define_matrix(f"fk_c{i}", constraints.sphere_centre(i, q)) for i in range(3)]
    a = prog.define_matrix("fk_a", centres[1] - centres[0])
    b = prog.define_matrix("fk_b", centres[2] - centres[0])
    n = prog.define_matrix("fk_n", a.cross(b))
    aa = prog.define("fk_aa", a.dot(a))
    bb = prog.define("fk_bb", b.dot(b))
    nn = prog.define("fk_nn", n.dot(n))
    o = prog.define_matrix("fk_o", (aa * b.cross(n) + bb * n.cross(a)) / (2 * nn))
    h2 = prog.define("fk_h2", PARAMS.l_b ** 2 - o.dot(o))
    t = prog.define("fk_t", sp.sign(n[2]) * sp.sqrt(h2 / nn))
    x = prog.define_matrix("fk_x", centres[0] + o - t * n)
    checks = [
        Check("assembly", (h2 / PARAMS.l_b ** 2,), 0.0, UNREACHABLE,
              "the three forearm spheres meet (the loops close for this q)"),
        Check("centres", (nn / (aa * bb),), tol.singular ** 2, SINGULAR,
              "the three sphere centres are not collinear"),
    ]
    return x, checks


@dataclass(frozen=True)
class ClosureTerms:
    """dPhi/dX (rows 2 s_i^T), the diagonal of dPhi/dq (2 s_i^T b_i) and the inverse of dPhi/dX."""

    q: sp.Matrix
    x: sp.Matrix
    phi_x: sp.Matrix
    phi_q: sp.Matrix
    inv_phi_x: Inverse3
    raw_phi_x: sp.Matrix
    raw_phi_q: sp.Matrix


def closure_terms(prog: Program, q: sp.Matrix, x: sp.Matrix) -> ClosureTerms:
    """Gradients of the closure at (q, x) (Codourey eq. 12)."""
    raw_x, raw_q = constraints.closure_gradients(q, x)
    phi_x = prog.define_matrix("phi_x", raw_x)
    phi_q = sp.diag(*[prog.define(f"phi_q{i}", raw_q[i, i]) for i in range(3)])
    return ClosureTerms(q, x, phi_x, phi_q, inverse3(prog, "phi_x", phi_x), raw_x, raw_q)


def closure_checks(prog: Program, ct: ClosureTerms, serial: bool, parallel: bool,
                   residual: bool = True, tol: Tolerances = Tolerances()) -> list[Check]:
    """Checks of a kernel that takes (q, x): x closes the loops (BAD_INPUT, skipped
    when x comes from fk), then the type-2 (parallel) and type-1 (serial)
    singularity measures (SINGULAR)."""
    p = PARAMS
    checks = []
    if residual:
        phi = [prog.define(f"phi{i}", constraints.closure(i, ct.q, ct.x)) for i in range(3)]
        checks.append(Check("closure", tuple(tol.closure - sp.Abs(r) / p.l_b ** 2 for r in phi),
                            0.0, BAD_INPUT, "|Phi_i(q, x)| / l_b^2 <= closure tolerance"))
    if parallel:
        checks.append(Check("parallel", (sp.Abs(ct.inv_phi_x.det) / (8 * p.l_b ** 3),),
                            tol.singular, SINGULAR, "|det[s_1 s_2 s_3]| / l_b^3 (type 2)"))
    if serial:
        checks.append(Check("serial", tuple(sp.Abs(ct.phi_q[i, i]) / (2 * p.l_a * p.l_b)
                                            for i in range(3)),
                            tol.singular, SINGULAR, "|s_i . b_i| / (l_a l_b) (type 1)"))
    return checks


def jacobian(prog: Program, ct: ClosureTerms) -> sp.Matrix:
    """J = -(dPhi/dX)^-1 dPhi/dq, X-dot = J q-dot (Codourey eq. 13 with its missing inverse), (3, 3)."""
    return ct.inv_phi_x.solve(prog, "J", -ct.phi_q)


def jacobian_inverse(prog: Program, ct: ClosureTerms) -> sp.Matrix:
    """J^-1 = -(dPhi/dq)^-1 dPhi/dX (the thesis's J_theta(x), eq. 2.3), (3, 3).

    dPhi/dq is diagonal, so row i is -(dPhi_i/dX) / (dPhi_i/dq_i): J is never inverted.
    """
    return prog.define_matrix(
        "Jinv", sp.Matrix(3, 3, lambda i, j: -ct.phi_x[i, j] / ct.phi_q[i, i]))


def _closure_rates(ct: ClosureTerms, qd: sp.Matrix, xd: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    """Time derivatives of dPhi/dX and dPhi/dq along (q-dot, X-dot)."""
    coords = list(ct.q) + list(ct.x)
    rates = list(qd) + list(xd)
    return (ct.raw_phi_x.applyfunc(lambda e: time_derivative(e, coords, rates)),
            ct.raw_phi_q.applyfunc(lambda e: time_derivative(e, coords, rates)))


def jdot_qdot(prog: Program, ct: ClosureTerms, jac: sp.Matrix, qd: sp.Matrix) -> sp.Matrix:
    """J-dot q-dot from the twice-differentiated closure (Codourey eq. 14), (3,).

    d/dt (Phi_X X-dot + Phi_q q-dot) = 0 gives X-ddot = J q-ddot + J-dot q-dot with
    J-dot q-dot = -Phi_X^-1 (Phi_X-dot X-dot + Phi_q-dot q-dot), X-dot = J q-dot.
    """
    xd = prog.define_matrix("xd", jac * qd)
    dphi_x, dphi_q = _closure_rates(ct, qd, xd)
    bias = prog.define_matrix("bias", -(dphi_x * xd + dphi_q * qd))
    return ct.inv_phi_x.solve(prog, "jdqd", bias)


def jacobian_rate(prog: Program, ct: ClosureTerms, jac: sp.Matrix, qd: sp.Matrix) -> sp.Matrix:
    """J-dot = -Phi_X^-1 (Phi_X-dot J + Phi_q-dot), the matrix with J-dot q-dot above (3, 3)."""
    xd = prog.define_matrix("xd", jac * qd)
    dphi_x, dphi_q = _closure_rates(ct, qd, xd)
    rhs = prog.define_matrix("jdot_rhs", -(dphi_x * jac + dphi_q))
    return ct.inv_phi_x.solve(prog, "Jdot", rhs)
