"""Forward dynamics from the constrained equations, well-conditioned at both singularities.

In the six coordinates y = (q, X) the robot obeys (thesis eq. 2.4, 2.9; the
closure Phi(q, X) = 0 with C = (1/2) dPhi/dy = [diag(D) | S], 3 x 6):

    A y-ddot = f + C^T lambda,   f = (tau, 0) - B y-dot - dV/dy,
    C y-ddot = -v                (the twice-differentiated closure, Codourey eq. 14)

with A the metric of the kinetic energy and v the velocity products of
(1/2) Phi-ddot.  The range-space (Schur complement) solution is

    z = A^-1 f,  Y = A^-1 C^T,  W = C Y,  W lambda = -v - C z,  y-ddot = z + Y lambda,

and q-ddot is the first three entries.  W is singular only where C loses
rank: at a type-1 singularity D is singular but S is not, at a type-2 one S is
singular but D is not, so W stays regular at either (only a combined
singularity, where some u has D u = 0 and S^T u = 0, makes it singular).  The
joint-space route q-ddot = M^-1 (tau - c - g) with M = G^T A G, G = [1; J],
is not: J = -S^-1 D grows like 1/mu_2 towards a type-2 singularity, M and c + g
like 1/mu_2^2, and q-ddot, which stays bounded, is the small difference of
huge numbers (cond(M) 1e11 with every digit lost at states that passed its
check).  A and W are symmetric positive definite and solved by LDL^T.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from . import kinematics
from .program import SINGULAR, TOL, Check, Program


@dataclass(frozen=True)
class LDLT:
    """A = L diag(d) L^T of a symmetric n x n matrix: unit lower ``l``, pivots ``d``,
    their reciprocals ``inv_d`` and the diagonal of A (for the pivot ratios)."""

    l: sp.Matrix
    d: tuple[sp.Expr, ...]
    inv_d: tuple[sp.Expr, ...]
    diag: tuple[sp.Expr, ...]

    def solve(self, prog: Program, name: str, rhs: sp.Matrix) -> sp.Matrix:
        """A^-1 rhs by forward substitution, scaling, back substitution (shape of rhs)."""
        n = self.l.shape[0]
        cols = []
        for c in range(rhs.shape[1]):
            w = [sp.Integer(0)] * n
            for i in range(n):
                w[i] = prog.define(f"{name}_f{i}{c}", rhs[i, c] - sum(
                    (self.l[i, k] * w[k] for k in range(i)), sp.Integer(0)))
            u = [sp.Integer(0)] * n
            for i in reversed(range(n)):
                u[i] = prog.define(f"{name}_{i}{c}", w[i] * self.inv_d[i] - sum(
                    (self.l[k, i] * u[k] for k in range(i + 1, n)), sp.Integer(0)))
            cols.append(u)
        return sp.Matrix(n, rhs.shape[1], lambda i, c: cols[c][i])

    def pivot_values(self, tol: sp.Expr) -> tuple[sp.Expr, ...]:
        """(d_k - tol A_kk) (d_k / d_k) per pivot: >= 0 iff d_k / A_kk >= tol; NaN (a
        failing check) when d_k = 0, since 0 * (1/0) is NaN."""
        return tuple((d - tol * a) * (d * inv) for d, inv, a in zip(self.d, self.inv_d, self.diag))


def ldlt(prog: Program, name: str, a: sp.Matrix) -> LDLT:
    """LDL^T of the symmetric matrix ``a`` without pivoting (entries below the diagonal
    are read); exact zeros of ``a`` stay zeros of ``l`` (a diagonal ``a`` costs n divisions)."""
    n = a.shape[0]
    l = sp.eye(n)
    d, inv_d = [], []
    for j in range(n):
        dj = prog.define(f"{name}_d{j}", a[j, j] - sum(
            (l[j, k] ** 2 * d[k] for k in range(j)), sp.Integer(0)))
        d.append(dj)
        inv_d.append(prog.define(f"{name}_inv_d{j}", 1 / dj))
        for i in range(j + 1, n):
            num = a[i, j] - sum((l[i, k] * l[j, k] * d[k] for k in range(j)), sp.Integer(0))
            l[i, j] = prog.define(f"{name}_l{i}{j}", num * inv_d[j])
    return LDLT(l, tuple(d), tuple(inv_d), tuple(a[k, k] for k in range(n)))


def forward_dynamics(prog: Program, ct: kinematics.ClosureTerms, a: sp.Matrix,
                     f: sp.Matrix, v: sp.Matrix) -> tuple[sp.Matrix, list[Check]]:
    """q-ddot (3,) from A (6, 6), f (6,) and the closure's velocity products v (3,) by the
    range-space method of the module docstring; check: every LDL^T pivot of A and of
    W is at least tol_singular times its diagonal entry (SINGULAR otherwise)."""
    c = sp.Matrix.hstack(sp.diag(*ct.d), ct.s)
    fa = ldlt(prog, "A", a)
    y = fa.solve(prog, "Y", c.T)
    z = fa.solve(prog, "z", f)
    w = sp.zeros(3, 3)
    for i in range(3):
        for j in range(i + 1):
            w[i, j] = w[j, i] = prog.define(f"W_{i}{j}", (c[i, :] * y[:, j])[0, 0])
    r = prog.define_matrix("r", -v - c * z)
    fw = ldlt(prog, "W", w)
    lam = fw.solve(prog, "lam", r)
    qdd = prog.define_matrix("qdd", z[:3, 0] + y[:3, :] * lam)
    check = Check("constrained", fa.pivot_values(TOL.singular) + fw.pivot_values(TOL.singular),
                  0.0, SINGULAR,
                  "the constrained equations are regular: every LDL^T pivot of the metric A "
                  "and of W = C A^-1 C^T is >= tol_singular times its diagonal entry")
    return qdd, [check, _metric_check(prog, ct, a, fa)]


def _metric_check(prog: Program, ct: kinematics.ClosureTerms, a: sp.Matrix, fa: LDLT) -> Check:
    """tr M tr (A^-1)_qq <= 1 / tol_metric, M = G^T A G, G = [1; J], J = -S^-1 diag(D).

    q-ddot = z_q + Y_q lambda is a cancellation: both terms are ~ |f_q| times
    (A^-1)_qq, q-ddot ~ |f_q| / lambda_max(M) for f_q along M's stiffest
    direction, so the relative error is ~ eps lambda_max(M) lambda_max((A^-1)_qq)
    <= eps tr M tr (A^-1)_qq (both SPD).  Large where the arms carry almost
    none of the inertia (a lumped robot with I_b << m_nt l^2) and towards
    type 2 (J ~ 1/mu_2).  Scale-free (kg m^2 times 1 / (kg m^2)); an overflow
    to inf or a NaN fails."""
    jac = ct.inv_s.neg_solve(prog, "Jm", sp.diag(*ct.d))
    g = sp.Matrix.vstack(sp.eye(3), jac)
    ag = prog.define_matrix("Mm_ag", a * g)
    tr_m = prog.define("Mm_tr", sum((g[:, k].dot(ag[:, k]) for k in range(3)), sp.Integer(0)))
    ainv = fa.solve(prog, "Ainv_q", sp.eye(6)[:, :3])
    tr_ainv = prog.define("Ainv_q_tr", ainv[0, 0] + ainv[1, 1] + ainv[2, 2])
    return Check("metric", (1 - TOL.metric * (tr_m * tr_ainv),), 0.0, SINGULAR,
                 "the arms carry enough of the inertia: tr M * tr (A^-1)_qq <= 1 / tol_metric")


def mass_matrix_check(prog: Program, m: sp.Matrix) -> Check:
    """M is positive definite with a margin: mu = 9 det M / (tr M m2) >= tol_definite,
    m2 the sum of the principal 2x2 minors, det M the product of the LDL^T pivots
    (Cholesky is backward stable for a positive definite M; a cofactor expansion
    of det M can lose every digit).  For eigenvalues l1 <= l2 <= l3, tr M <= 3 l3
    and m2 <= 3 l2 l3 give mu >= l1 / l3, and tr M >= l3, m2 >= l2 l3 give
    mu <= 9 l1 / l3: a pass means l1 >= (tol_definite / 9) l3, far above the
    round-off of M's entries, so the M returned is positive definite (and any
    eigenvalue solver finds it so).  Every factor is scaled by 1 / tr M, so the
    value underflows for no mass, however small.  M = 0 gives NaN and fails
    (SINGULAR)."""
    fm = ldlt(prog, "Mchk", m)
    inv_trace = prog.define("Mchk_inv_tr", 1 / (m[0, 0] + m[1, 1] + m[2, 2]))
    # scaled by 1 / tr M (mu is scale-free), so that neither det M nor the minors
    # underflow for tiny masses; M = 0 gives 0 * inf = NaN
    det = prog.define("Mchk_det", (fm.d[0] * inv_trace) * (fm.d[1] * inv_trace)
                      * (fm.d[2] * inv_trace))
    minors = sum(((m[i, i] * inv_trace) * (m[j, j] * inv_trace) - (m[i, j] * inv_trace) ** 2
                  for i, j in ((0, 1), (0, 2), (1, 2))), sp.Integer(0))
    return Check("definite", (9 * det - TOL.definite * minors,), 0.0, SINGULAR,
                 "M is positive definite: 9 det M / (tr M * sum of its principal 2x2 minors) "
                 ">= tol_definite, det M from the LDL^T pivots")
