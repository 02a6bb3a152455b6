"""The three loop-closure constraints and what follows from them by differentiation.

Phi_i(q, X) = ||B_i - C_i||^2 - l_b^2 = 0   (Codourey eq. 5-6, thesis eq. 1.9).

Everything downstream (IK coefficients, sphere centres, dPhi/dX, dPhi/dq and
their time derivatives) is obtained from these expressions by SymPy, not typed
in.  Note on Codourey eq. 7: with the conventions' elbow, s_i = B_i - C_i
= X - Rz(phi_i)[R + l_a cos q_i, 0, -l_a sin q_i]^T with R = r_a - r_b; the
printed (7) adds an unrotated [l_a cos q_i, 0, -l_a sin q_i]^T instead of
subtracting the rotated one (tests/test_codourey.py shows it).
"""

from __future__ import annotations

import sympy as sp

from .family import RobotDescription
from .geometry import elbow, plate_joint, to_arm_frame
from .program import Program
from .symbols import PARAMS, Q, X


def closure(i: int, q: sp.Matrix = Q, x: sp.Matrix = X,
            desc: RobotDescription | None = None) -> sp.Expr:
    """Phi_i(q, X) = s_i . s_i - l_b^2 with s_i = B_i - C_i (m^2); C_i the description's
    actuated point (default: the rotary Delta's elbow)."""
    point = elbow(i, q[i]) if desc is None else desc.actuated_point(i, q[i])
    s = plate_joint(i, x) - point
    phi = sp.expand((s.T * s)[0, 0] - PARAMS.l_b ** 2)
    return sp.expand(phi.subs(sp.sin(q[i]) ** 2, 1 - sp.cos(q[i]) ** 2))


def closures(q: sp.Matrix = Q, x: sp.Matrix = X) -> sp.Matrix:
    """Phi(q, X), shape (3,)."""
    return sp.Matrix([closure(i, q, x) for i in range(3)])


def closure_gradients(q: sp.Matrix = Q, x: sp.Matrix = X) -> tuple[sp.Matrix, sp.Matrix]:
    """(dPhi/dX, dPhi/dq), each (3, 3): rows 2 s_i^T and diag(2 s_i^T b_i) (eq. 12)."""
    phi = closures(q, x)
    phi_x = phi.jacobian(x).applyfunc(sp.expand)
    phi_q = phi.jacobian(q).applyfunc(sp.expand)
    for i in range(3):
        for j in range(3):
            assert i == j or phi_q[i, j] == 0, "closure i must depend on q_i only"
    return phi_x, phi_q


def sphere_centre(i: int, q: sp.Matrix = Q, desc: RobotDescription | None = None
                  ) -> sp.Matrix:
    """P_i(q) with Phi_i = ||X - P_i||^2 - l_b^2: P_i = X - (1/2) dPhi_i/dX (3,)."""
    phi = closure(i, q, X, desc)
    grad = sp.Matrix([sp.diff(phi, xk) for xk in X])
    centre = (X - grad / 2).applyfunc(sp.expand)
    assert all(sp.diff(c, xk) == 0 for c in centre for xk in X)
    return centre


def trig_coefficients(i: int, x: sp.Matrix = X) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(A, B, C) with Phi_i = A sin q_i + B cos q_i + C (conventions "Elbows out").

    In arm i's frame: A = 2 l_a z_i, B = -2 l_a (x_i - R), C = (x_i - R)^2 +
    y_i^2 + z_i^2 + l_a^2 - l_b^2 (m^2); extracted from Phi_i, not typed in.
    """
    qi = Q[i]
    s, c = sp.Symbol("_s", real=True), sp.Symbol("_c", real=True)
    phi = sp.expand(closure(i, Q, x).subs({sp.sin(qi): s, sp.cos(qi): c}))
    phi = sp.expand(phi.subs(s ** 2, 1 - c ** 2))
    poly = sp.Poly(phi, s, c)
    assert poly.total_degree() == 1, "closure must be linear in sin q_i, cos q_i"
    a = poly.coeff_monomial(s)
    b = poly.coeff_monomial(c)
    rest = sp.expand(phi - a * s - b * c)
    return sp.expand(a), sp.expand(b), rest


def factored_trig_coefficients(prog: Program, i: int, x: sp.Matrix = X
                               ) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(A, B, C) of arm i as ``trig_coefficients`` gives them, with the
    differences kept factored: in arm i's frame, u = x_i - R (R = r_a - r_b, a program
    symbol), A = 2 l_a z_i, B = -2 l_a u, C = u^2 + y_i^2 + z_i^2 + (l_a - l_b)(l_a + l_b).

    The expanded C holds r_a^2 + r_b^2 - 2 r_a r_b and l_a^2 - l_b^2: with r_a ~ r_b >> l_a
    its round-off ~ eps r_a^2 dwarfs C itself (libFuzzer found q 0.1 rad off with OK at
    r_a = 32.5 m, l_a = 4.8e-4 m).  Factored, C carries ~ eps (C + 2 l_b^2), the size the
    reach checks assume.  Checked against the closure by SymPy.
    """
    p = PARAMS
    xi, yi, zi = to_arm_frame(i, x)
    radial = prog.define(f"ik_R{i}", p.r_a - p.r_b)
    u = prog.define(f"ik_u{i}", xi - radial)
    v = prog.define(f"ik_v{i}", yi)
    coeffs = (2 * p.l_a * zi, -2 * p.l_a * u,
              u ** 2 + v ** 2 + zi ** 2 + (p.l_a - p.l_b) * (p.l_a + p.l_b))
    subs = {radial: p.r_a - p.r_b, u: xi - (p.r_a - p.r_b), v: yi}
    for mine, ref in zip(coeffs, trig_coefficients(i, x)):
        assert sp.expand(sp.sympify(mine).subs(subs) - ref) == 0, "IK coefficients of the closure"
    return coeffs


def centre_parts(i: int, qi: sp.Expr, desc: RobotDescription) -> tuple[sp.Matrix, sp.Matrix]:
    """(O_i, a_i) with P_i(q_i) = O_i + a_i(q_i): O_i the terms of the sphere centre that
    do not move with q_i (for an arm Rz(phi_i)[r_a - r_b, 0, 0], so X - O_i = B_i - A_i, the
    plate point seen from the motor point), written in R = r_a - r_b (symbol ``RADIAL``), and
    a_i what moves (an arm's vector Rz(phi_i)[l_a cos q_i, 0, -l_a sin q_i]) (3,) each."""
    p = PARAMS
    centre = desc.sphere_centre(i, qi).applyfunc(sp.expand)
    fixed = centre.applyfunc(lambda e: sum((t for t in sp.Add.make_args(e) if not t.has(qi)),
                                           sp.Integer(0)))
    moving = (centre - fixed).applyfunc(sp.expand)
    fixed = fixed.applyfunc(lambda e: sp.expand(e.subs(p.r_a, RADIAL + p.r_b)))
    return fixed, moving


#: R = r_a - r_b, the offset of the sphere centres' fixed part (``centre_parts``).
RADIAL = sp.Symbol("R_radial", real=True)
