"""Inverse and forward kinematics, J, J^-1, J-dot q-dot, all from the closure Phi(q, X) = 0.

Every function appends assignments to a ``Program`` and returns symbols.  The
robot is a ``family.RobotDescription``: its actuated points C_i(q_i) give the
sphere centres P_i = C_i - Rz(phi_i)[r_b, 0, 0]^T and everything below follows
from Phi_i = |X - P_i|^2 - l_b^2 by SymPy (``ClosureTerms.desc`` carries it on).
``inverse_kinematics`` is the rotary chain's IK (the description holds each
family's).  Units (rotary): q in rad, X in m, J in m/rad, J^-1 in rad/m,
J-dot q-dot in m/s^2; a prismatic family has q in m and J dimensionless.
"""

from __future__ import annotations

from dataclasses import dataclass
import sympy as sp

from . import constraints
from .family import RobotDescription
from .program import (SINGULAR, TOL, UNREACHABLE, Check, Inverse3, Program,
                      inverse3)
from .symbols import PARAMS


def inverse_kinematics(prog: Program, x: sp.Matrix
                       ) -> tuple[sp.Matrix, list[Check]]:
    """Elbows-out IK: per arm A sin q + B cos q + C = 0 (conventions, thesis eq. 1.10).

    The root q = atan2(A, B) + acos(-C / rho), rho = sqrt(A^2 + B^2), wrapped to
    (-pi, pi], is evaluated as one atan2 of its sine and cosine scaled by rho^2
    (angle-addition formula):  sin q rho^2 = -A C + B w,  cos q rho^2 = -B C - A w,
    w = sqrt(A^2 + B^2 - C^2).  No tan(q/2) form, so no 0/0 where C = B
    (the singularity Codourey warns about in section 2).
    Returns q (3,) and the checks: real root (UNREACHABLE), the roots not within
    tol_reach of merging, measured against the round-off of w^2 (SINGULAR: q
    would carry ~ eps (rho + 2 T) / w, T = C + 2 l_b^2), plate point
    off the motor axis A = B = 0 (SINGULAR).
    """
    p = PARAMS
    q, disc, margin, axis, cs = [], [], [], [], []
    for i in range(3):
        a, b, c = (prog.define(f"ik_{n}{i}", e)
                   for n, e in zip("abc", constraints.factored_trig_coefficients(prog, i, x)))
        rho2 = prog.define(f"ik_rho2_{i}", a ** 2 + b ** 2)
        d = prog.define(f"ik_disc{i}", rho2 - c ** 2)
        w = prog.define(f"ik_w{i}", sp.sqrt(d))
        raw = prog.define(f"ik_atan{i}", sp.atan2(-a * c + b * w, -b * c - a * w))
        # atan2 gives -pi for a sine of -0 (or one that rounds away); the contract's
        # range is (-pi, pi]: sign(raw + pi) is 0 exactly there (raw = -pi exactly,
        # the sum exact), and 1 elsewhere, so -pi alone becomes pi.
        q.append(prog.define(f"ik_q{i}", raw + 2 * sp.pi * (1 - sp.sign(raw + sp.pi))))
        disc.append(d)
        # d = rho^2 - C^2 is a difference: near the reach limit (|C| ~ rho) its
        # round-off is ~ eps (rho^2 + 2 rho T), T = C + 2 l_b^2 the sum of C's
        # positive terms ((x_i - R)^2 + y_i^2 + z_i^2 + l_a^2 + l_b^2), which can
        # dwarf rho when the target is near a motor axis.  2 rho T <= rho^2 + T^2.
        cs.append(c)
        t = c + 2 * p.l_b ** 2
        margin.append(d - TOL.reach ** 2 * (2 * rho2 + t ** 2))
        axis.append(rho2 - TOL.singular ** 2 * 4 * p.l_a ** 2 * p.l_b ** 2)
    checks = [
        Check("reach", tuple(disc), 0.0, UNREACHABLE,
              "A^2 + B^2 - C^2 >= 0 on every arm (the target is reachable)"),
        Check("reach_limit", tuple(margin), 0.0, SINGULAR,
              "off the reach limit, where the two roots merge (a type-1 singularity): "
              "A^2 + B^2 - C^2 >= tol_reach^2 (2 (A^2 + B^2) + T^2) on every arm, T = C + "
              "2 l_b^2 the sum of C's positive terms"),
        Check("motor_axis", tuple(axis), 0.0, SINGULAR,
              "the plate point is off every motor axis: (A^2 + B^2) / (4 l_a^2 l_b^2)"
              " >= tol_singular^2"),
        # C = |e|^2 + l_a^2 - l_b^2 (e: plate point minus motor point, arm frame) sums
        # terms of total size C + 2 l_b^2 = |e|^2 + l_a^2 + l_b^2, so w^2 = rho^2 - C^2
        # carries ~ eps |C| (C + 2 l_b^2) and q ~ eps (C + 2 l_b^2) / w (not eps rho / w:
        # with l_b >> l_a the terms of C dwarf rho).  C + 2 l_b^2 >= 2 l_a l_b, so the
        # check also bounds the type-1 measure w / (2 l_a l_b) = |s_i.b_i| / (l_a l_b).
        Check("reach_margin", tuple(d - TOL.ik_reach ** 2 * (c + 2 * p.l_b ** 2) ** 2
                                    for d, c in zip(disc, cs)), 0.0, SINGULAR,
              "away from the reach limit, on the scale of the terms of C: "
              "w_i / (C_i + 2 l_b^2) >= tol_ik_reach"),
    ]
    return sp.Matrix(q), checks


def forward_kinematics(prog: Program, q: sp.Matrix, desc: RobotDescription
                       ) -> tuple[sp.Matrix, list[Check]]:
    """Plate position from q: the lower intersection of the three spheres (conventions).

    Sphere i has centre P_i(q) = X - (1/2) dPhi_i/dX and radius l_b.  With
    a = P_2 - P_1, b = P_3 - P_1, n = a x b, the circumcentre of the centres is
    P_1 + o, o = (|a|^2 (b x n) + |b|^2 (n x a)) / (2 |n|^2), and
    X = P_1 + o - sign(n_z) sqrt((l_b^2 - |o|^2) / |n|^2) n, the root with the
    smaller z.  No division by differences of heights, so no special case
    when the centres are level.  sign(n_z) is taken as +1 at n_z = 0 (the plane
    of the centres vertical, both roots at the same height): fk then returns one
    of the two roots, never their midpoint.  Returns X (3,) and the checks: the
    spheres meet (UNREACHABLE), the plate is not within tol_fold l_b of the
    plane of the centres (SINGULAR: there x loses ~ eps l_b^2 / h), the centres
    are not collinear (SINGULAR).  The scale of the centres' coordinates (``desc.centre_scale``,
    |r_a - r_b| + l_a for the rotary Delta) sets the two checks of the coordinates' round-off.
    """
    p = PARAMS
    centres = []
    for i in range(3):
        assert (desc.sphere_centre(i, q[i]) - constraints.sphere_centre(i, q, desc)
                ).applyfunc(sp.expand).is_zero_matrix
        centres.append(desc.centre_program(prog, i, q[i]))
    a = prog.define_matrix("fk_a", centres[1] - centres[0])
    b = prog.define_matrix("fk_b", centres[2] - centres[0])
    n = prog.define_matrix("fk_n", a.cross(b))
    aa = prog.define("fk_aa", a.dot(a))
    bb = prog.define("fk_bb", b.dot(b))
    nn = prog.define("fk_nn", n.dot(n))
    half_inv_nn = prog.define("fk_half_inv_nn", 1 / (2 * nn))
    o = prog.define_matrix("fk_o", (aa * b.cross(n) + bb * n.cross(a)) * half_inv_nn)
    h2 = prog.define("fk_h2", p.l_b ** 2 - o.dot(o))
    sign_nz = prog.define("fk_sign_nz", sp.sign(n[2]))
    side = prog.define("fk_side", sign_nz + 1 - sp.Abs(sign_nz))
    t = prog.define("fk_t", side * sp.sqrt(2 * h2 * half_inv_nn))
    x = prog.define_matrix("fk_x", centres[0] + o - t * n)
    checks = [
        Check("assembly", (h2,), 0.0, UNREACHABLE,
              "the three forearm spheres meet (the loops close for this q)"),
        Check("fold", (h2 - TOL.fold ** 2 * p.l_b ** 2,), 0.0, SINGULAR,
              "the plate is off the plane of the sphere centres, where the two assembly "
              "modes merge (a type-2 singularity): h / l_b >= tol_fold"),
        Check("centres", (nn - TOL.singular ** 2 * aa * bb,), 0.0, SINGULAR,
              "the sphere centres are not collinear: |a x b|^2 / (|a|^2 |b|^2) >= "
              "tol_singular^2"),
        # The centres' coordinates carry ~ eps reach (reach: the centre scale below), so
        # n = a x b carries ~ eps reach (|a| + |b|): where the centres nearly coincide
        # (|a|, |b| << reach; r_a ~ 0, r_b ~ l_a, arms level) the check above passes on
        # noise (libFuzzer: x 2e-5 l_b off with OK).
        Check("centres_scaled", (nn - TOL.singular ** 2 * desc.centre_scale ** 2 * 2 * (aa + bb),),
              0.0, SINGULAR, "the sphere centres are apart on the scale of their coordinates: "
              f"|a x b| / (({desc.centre_scale_text}) sqrt(2 (|a|^2 + |b|^2))) >= tol_singular"),
        # h^2 = l_b^2 - |o|^2 carries ~ eps l_b^2 / sin(a, b) (the circumcentre o divides
        # by |a x b|^2), not eps l_b^2: with nearly collinear centres the fold check admitted
        # a computed h^2 = +2.5e-14 l_b^2 for a true -2.3e-15 (spheres that miss).
        Check("fold_centres", (h2 * nn - TOL.fold ** 2 * p.l_b ** 2 * aa * bb,), 0.0, SINGULAR,
              "off the fold on the scale of the circumcentre's round-off: (h / l_b) "
              "|a x b| / (|a| |b|) >= tol_fold"),
        # |det S| = h |n| at the solution (s_i = X - P_i, det S = s_1 . (a x b))
        Check("fk_parallel", (h2 * nn - TOL.fk_parallel ** 2 * p.l_b ** 6,), 0.0, SINGULAR,
              "away from the assembly limit: |det S| / l_b^3 = h |a x b| / l_b^3 >= "
              "tol_fk_parallel"),
        # The centres' coordinates are up to reach = |r_a - r_b| + l_a (radially and in
        # z), so a, b, o carry ~ eps reach and h^2 = l_b^2 - |o|^2 ~ eps (l_b + reach)^2,
        # not eps l_b^2: with l_a >> l_b the fold check above admits spheres that miss.
        Check("fk_fold_scaled", (h2 - TOL.fk_parallel ** 2 * (p.l_b + desc.centre_scale) ** 2,),
              0.0, SINGULAR, "off the fold on the scale of the coordinates: h / (l_b + "
              f"{desc.centre_scale_text}) >= tol_fk_parallel"),
        # The root is picked by sign(n_z); n_z carries ~ eps reach (|a| + |b|), so where
        # the plane of the centres is that close to vertical fk could return the other
        # assembly mode (both at nearly the same height, up to 2 l_b apart).
        Check("fk_mode", (n[2] ** 2 - TOL.fk_parallel ** 2 * desc.centre_scale
                          ** 2 * 2 * (aa + bb),), 0.0, SINGULAR,
              f"the assembly mode is decided: |n_z| / (({desc.centre_scale_text}) sqrt(2 (|a|^2 + "
              "|b|^2))) >= tol_fk_parallel"),
    ]
    return x, checks


@dataclass(frozen=True)
class ClosureTerms:
    """The closure's first and second derivatives at (q, x), kept in Codourey's structure.

    With Phi_i = s_i . s_i - l_b^2 and s_i = X - P_i(q_i) (= B_i - C_i, eq. 7 corrected):
    ``s`` (3, 3) has rows s_i^T = (1/2) dPhi_i/dX, ``d`` (3,) holds
    D_i = s_i . b_i = (1/2) dPhi_i/dq_i with b_i = ds_i/dq_i (eq. 11), and
    ``h`` (3,) holds H_i = b_i . b_i + s_i . d^2 s_i/dq_i^2 = (1/2) d^2 Phi_i/dq_i^2.
    ``inv_s`` is S^-1 as adjugate / determinant.
    """

    q: sp.Matrix
    x: sp.Matrix
    desc: RobotDescription
    s: sp.Matrix
    b: sp.Matrix
    h: sp.Matrix
    d: sp.Matrix
    inv_s: Inverse3

    @property
    def phi_x(self) -> sp.Matrix:
        """dPhi/dX = 2 S (3, 3)."""
        return 2 * self.s

    @property
    def phi_q(self) -> sp.Matrix:
        """dPhi/dq = 2 diag(D) (3, 3)."""
        return 2 * sp.diag(*self.d)


def closure_terms(prog: Program, q: sp.Matrix, x: sp.Matrix, desc: RobotDescription
                  ) -> ClosureTerms:
    """s_i, b_i, D_i and H_i from the closure by the chain rule (Codourey eq. 7-12).

    dPhi_i/dX = (dPhi_i/ds_i) (ds_i/dX), all derivatives taken by SymPy; the factor 2
    of dPhi/ds = 2 s is divided out (it cancels in every solve).  The sphere centres
    are the description's.  D_i and H_i are formed from delta_i = X - O_i, the plate
    point seen from the motor point, not from s_i: with P_i = O_i + a_i(q_i)
    (``constraints.centre_parts``), s_i = delta_i - a_i, so D_i = delta_i . b_i - a_i . b_i
    and H_i = delta_i . b2_i + (b_i . b_i - a_i . b2_i), the q-only terms simplified by
    SymPy (0 and 0 for an arm, which turns at constant length; q_i and 1 for a rail).
    From s_i they cancel terms ~ l_a l_b down to ~ l_a |delta_i|: libFuzzer found
    J-dot q-dot 3e-5 off with OK where every plate point is near its motor axis
    (r_a ~ r_b, l_a ~ l_b, the plate near the origin).
    """
    p = PARAMS
    rows_s, rows_b, d, h = [], [], [], []
    radial = prog.define("R", p.r_a - p.r_b)
    for i in range(3):
        centre = desc.centre_program(prog, i, q[i])
        s_i = prog.define_matrix(f"s{i}", x - centre)
        s_expr = x - desc.sphere_centre(i, q[i])
        assert (s_expr.jacobian(x) - sp.eye(3)).is_zero_matrix
        b_expr, b2_expr = sp.diff(s_expr, q[i]), sp.diff(s_expr, q[i], 2)
        b_i = prog.define_matrix(f"b{i}", b_expr)
        fixed, arm = constraints.centre_parts(i, q[i], desc)
        delta = prog.define_matrix(f"dl{i}", x - fixed.subs(constraints.RADIAL, radial))
        turn = sp.simplify(-arm.dot(b_expr))
        bend = sp.simplify(b_expr.dot(b_expr) - arm.dot(b2_expr))
        raw = (x - fixed.subs(constraints.RADIAL, p.r_a - p.r_b))
        assert sp.simplify(raw.dot(b_expr) + turn - s_expr.dot(b_expr)) == 0
        assert sp.simplify(raw.dot(b2_expr) + bend - b_expr.dot(b_expr)
                           - s_expr.dot(b2_expr)) == 0
        rows_s.append(s_i.T)
        rows_b.append(b_i.T)
        d.append(prog.define(f"D{i}", delta.dot(b_i) + turn))
        h.append(prog.define(f"H{i}", delta.dot(prog.define_matrix(f"bb{i}", b2_expr)) + bend))
    smat = sp.Matrix.vstack(*rows_s)
    return ClosureTerms(q, x, desc, smat, sp.Matrix.vstack(*rows_b), sp.Matrix(h),
                        sp.Matrix(d), inverse3(prog, "S", smat))


def jacobian(prog: Program, ct: ClosureTerms) -> sp.Matrix:
    """J = -(dPhi/dX)^-1 dPhi/dq = -S^-1 diag(D), X-dot = J q-dot (Codourey eq. 13, whose
    printed form lacks the inverse), (3, 3)."""
    return ct.inv_s.neg_solve(prog, "J", sp.diag(*ct.d))


def jacobian_inverse(prog: Program, ct: ClosureTerms) -> sp.Matrix:
    """J^-1 = -(dPhi/dq)^-1 dPhi/dX (the thesis's J_theta(x), eq. 2.3), (3, 3).

    dPhi/dq is diagonal, so row i is -s_i^T / D_i: J is never inverted.
    """
    neg_inv_d = [prog.define(f"neg_inv_D{i}", -1 / ct.d[i]) for i in range(3)]
    return prog.define_matrix("Jinv", sp.Matrix(3, 3, lambda i, j: ct.s[i, j] * neg_inv_d[i]))


def plate_velocity(prog: Program, ct: ClosureTerms, qd: sp.Matrix) -> sp.Matrix:
    """X-dot = J q-dot = -S^-1 (D q-dot), without forming J (3,)."""
    return ct.inv_s.neg_solve(prog, "xd", sp.Matrix([ct.d[i] * qd[i] for i in range(3)]))


def velocity_products(prog: Program, ct: ClosureTerms, qd: sp.Matrix, xd: sp.Matrix
                      ) -> sp.Matrix:
    """Velocity-product part v of (1/2) Phi-ddot = S X-ddot + D q-ddot + v = 0 (3,).

    (1/2) d^2 Phi_i/dt^2 = s-dot_i . s-dot_i + s_i . s-ddot_i with s-dot_i = X-dot +
    b_i q-dot_i (eq. 10) and s-ddot_i = X-ddot + b_i q-ddot_i + (d^2 s_i/dq_i^2) q-dot_i^2,
    so v_i = s-dot_i . s-dot_i + s_i . (d^2 s_i/dq_i^2) q-dot_i^2 (Codourey eq. 14, its K
    corrected), formed as X-dot . (X-dot + 2 b_i q-dot_i) + H_i q-dot_i^2: the q-dot_i^2
    terms b_i . b_i and s_i . d^2 s_i/dq_i^2 nearly cancel where the plate point is near
    the motor axis, and H_i (``closure_terms``) holds their sum without that cancellation.
    """
    return prog.define_matrix("vprod", sp.Matrix(
        [xd.dot(xd + 2 * qd[i] * ct.b[i, :].T) + ct.h[i] * qd[i] ** 2 for i in range(3)]))


def velocity_bias(prog: Program, ct: ClosureTerms, qd: sp.Matrix, xd: sp.Matrix) -> sp.Matrix:
    """bias = -v, so that S X-ddot + D q-ddot = bias (3,)."""
    return -velocity_products(prog, ct, qd, xd)


def jdot_qdot(prog: Program, ct: ClosureTerms, jac: sp.Matrix | None, qd: sp.Matrix) -> sp.Matrix:
    """J-dot q-dot = -S^-1 v (Codourey eq. 14 with q-ddot = 0), (3,); ``jac`` is unused."""
    v = velocity_products(prog, ct, qd, plate_velocity(prog, ct, qd))
    return ct.inv_s.neg_solve(prog, "jdqd", v)


def plate_acceleration(prog: Program, ct: ClosureTerms, qd: sp.Matrix, qdd: sp.Matrix
                       ) -> sp.Matrix:
    """X-ddot = J q-ddot + J-dot q-dot = -S^-1 (v + D q-ddot) (eq. 25), (3,)."""
    v = velocity_products(prog, ct, qd, plate_velocity(prog, ct, qd))
    rhs = sp.Matrix([v[i] + ct.d[i] * qdd[i] for i in range(3)])
    return ct.inv_s.neg_solve(prog, "xdd", rhs)


def jacobian_transpose_times(prog: Program, ct: ClosureTerms, name: str, w: sp.Matrix
                             ) -> sp.Matrix:
    """J^T w = -diag(D) S^-T w, a joint torque from a plate force, without forming J (3,)."""
    neg = prog.define(f"{name}_neg_inv_det", -ct.inv_s.inv_det)
    sw = prog.define_matrix(f"{name}_st", (ct.inv_s.adj.T * w) * neg)
    return prog.define_matrix(name, sp.Matrix([ct.d[i] * sw[i] for i in range(3)]))


def jacobian_rate(prog: Program, ct: ClosureTerms, jac: sp.Matrix, qd: sp.Matrix) -> sp.Matrix:
    """J-dot = -S^-1 (S-dot J + D-dot), D-dot_i = s-dot_i . b_i + s_i . b-dot_i (3, 3).

    From d/dt (S J + diag D) = 0; J-dot q-dot equals ``jdot_qdot``.  With s-dot_i =
    X-dot + b_i q-dot_i, D-dot_i = X-dot . b_i + H_i q-dot_i (H_i: ``closure_terms``).
    """
    xd = prog.define_matrix("xdj", jac * qd)
    sd = prog.define_matrix("sd", sp.Matrix(3, 3, lambda i, j: xd[j] + ct.b[i, j] * qd[i]))
    d_dot = [prog.define(f"Dd{i}", xd.dot(ct.b[i, :].T) + ct.h[i] * qd[i]) for i in range(3)]
    rhs = prog.define_matrix("jdot_rhs", sd * jac + sp.diag(*d_dot))
    return ct.inv_s.neg_solve(prog, "Jdot", rhs)


def singularity_measures(prog: Program, ct: ClosureTerms) -> sp.Matrix:
    """Distances to both singularity kinds, dimensionless, 0 at the singularity (3,).

    [min_i |s_i . b_i| / (l_a l_b)   (type 1, serial: J^-1 blows up; / l_b on a rail,
                                      the cosine between forearm and rail),
     |det[s_1 s_2 s_3]| / l_b^3      (type 2, parallel: J, M, dynamics blow up),
     1 / (||J||_F ||J^-1||_F)        (inverse Frobenius condition number of J, <= 1/3)].
    The last is formed as |det S| / (||adj(S) diag(D)||_F sqrt(sum_i |s_i|^2 / D_i^2)),
    so it stays finite (0) at either singularity.
    """
    p = PARAMS
    serial = [sp.Abs(ct.d[i]) / ct.desc.serial_scale for i in range(3)]
    serial_min = prog.define("mu_serial", sp.Min(*serial))
    det = sp.Abs(ct.inv_s.det)
    parallel = prog.define("mu_parallel", det / p.l_b ** 3)
    adj_d = ct.inv_s.adj * sp.diag(*ct.d)
    norm_j = prog.define("mu_adj_d", sp.sqrt(sum(e ** 2 for e in adj_d)))
    norm_jinv = prog.define("mu_jinv", sp.sqrt(sum(ct.s[i, :].dot(ct.s[i, :]) / ct.d[i] ** 2
                                                   for i in range(3))))
    inv_cond = prog.define("mu_inv_cond", det / (norm_j * norm_jinv))
    return sp.Matrix([serial_min, parallel, inv_cond])
