"""Codourey's lumped dynamic model by the virtual-work principle (Codourey section 4).

Bodies: the three arms (inertia I_b about their motor axes, centre of mass
r_Gb) and the travelling plate carrying m_nt.  Units: torques in N m, M in
kg m^2, q-ddot in rad/s^2.

    tau = M q-ddot + c + g                                   (eq. 24, 27)
    M   = I_b 1 + m_nt J^T J                                 (eq. 27a, 34)
    c   = m_nt J^T (J-dot q-dot) = C(q, q-dot) q-dot          (eq. 27b)
    g   = dV/dq + J^T dV/dX,  V = m_nt g z - m_b r_Gb g sum sin q_i   (eq. 27c)

C = m_nt J^T J-dot is the Christoffel form: for the metric m_nt J^T J of a
point mass seen through X(q), the Christoffel symbols of the first kind are
m_nt sum_a J_ai d^2 X_a / dq_j dq_k, and summing them against q-dot_k gives
m_nt (J^T J-dot)_ij; I_b is constant.  Hence M-dot - 2C = m_nt (J-dot^T J -
J^T J-dot) is skew-symmetric.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from . import kinematics
from .family import LumpedMasses, arm_height  # noqa: F401 (re-exported)
from .program import Program
from .symbols import PARAMS


def lumped_masses(prog: Program) -> LumpedMasses:
    """m_nt = m_plate + m_payload + 3 (1 - r) m_forearm; m_b r_Gb = l_a (m_arm/2 + m_elbow
    + r m_forearm); I_b = i_motor + l_a^2 (m_arm/3 + m_elbow + r m_forearm)."""
    p = PARAMS
    r = p.r_forearm
    return LumpedMasses(
        m_nt=prog.define("m_nt", p.m_plate + p.m_payload + 3 * (1 - r) * p.m_forearm),
        mb_rgb=prog.define("mb_rgb", p.l_a * (p.m_arm / 2 + p.m_elbow + r * p.m_forearm)),
        i_b=prog.define("i_b", p.i_motor + p.l_a ** 2 * (p.m_arm / 3 + p.m_elbow
                                                         + r * p.m_forearm)),
    )


def potential_energy(lm: LumpedMasses, q: sp.Matrix, x: sp.Matrix) -> sp.Expr:
    """V(q, X) = m_nt g z - m_b r_Gb g sum_i sin q_i (J); arms' centres sit at z = -r_Gb sin q_i.

    In general V = m_nt g z + mb_rgb g sum_i height(q_i) (a rail: the carriages' heights).
    """
    return lm.m_nt * PARAMS.g * x[2] + lm.mb_rgb * PARAMS.g * sum(lm.height(qi) for qi in q)


def mass_matrix(prog: Program, lm: LumpedMasses, jac: sp.Matrix) -> sp.Matrix:
    """M = I_b 1 + m_nt J^T J (eq. 27a), symmetric (3, 3)."""
    m = sp.zeros(3, 3)
    for i in range(3):
        for j in range(i, 3):
            entry = lm.m_nt * sum(jac[k, i] * jac[k, j] for k in range(3))
            m[i, j] = m[j, i] = prog.define(f"M_{i}{j}", entry + (lm.i_b if i == j else 0))
    return m


def coriolis(prog: Program, lm: LumpedMasses, jac: sp.Matrix, jdqd: sp.Matrix) -> sp.Matrix:
    """c = m_nt J^T (J-dot q-dot) (eq. 27b), (3,)."""
    return prog.define_matrix("c", lm.m_nt * jac.T * jdqd)


def coriolis_matrix(prog: Program, lm: LumpedMasses, jac: sp.Matrix, jdot: sp.Matrix) -> sp.Matrix:
    """C(q, q-dot) = m_nt J^T J-dot, the Christoffel form with C q-dot = c, (3, 3)."""
    return prog.define_matrix("C", lm.m_nt * jac.T * jdot)


def gravity(prog: Program, lm: LumpedMasses, q: sp.Matrix, x: sp.Matrix,
            jac: sp.Matrix) -> sp.Matrix:
    """g = dV/dq + J^T dV/dX (eq. 27c: -J^T G_n - Gamma_Gb), the holding torque (3,)."""
    dv_dq, dv_dx = potential_gradients(lm, q, x)
    return prog.define_matrix("g", dv_dq + jac.T * dv_dx)


def gravity_terms_bound(lm: LumpedMasses, q: sp.Matrix, x: sp.Matrix,
                        jac: sp.Matrix) -> sp.Matrix:
    """|dV/dq| + |J|^T |dV/dX| componentwise (3,), N m: the sum of the absolute values
    of the terms of g (eq. 27c), which cancel where the arms' weight balances the
    plate's (closure_checks.cancellation_check)."""
    dv_dq, dv_dx = potential_gradients(lm, q, x)
    return sp.Matrix([sp.Abs(dv_dq[i]) + sum(sp.Abs(jac[k, i]) * sp.Abs(dv_dx[k]) for k in range(3))
                      for i in range(3)])


def potential_gradients(lm: LumpedMasses, q: sp.Matrix, x: sp.Matrix
                        ) -> tuple[sp.Matrix, sp.Matrix]:
    """(dV/dq, dV/dX), each (3,), by SymPy from ``potential_energy``."""
    v = potential_energy(lm, q, x)
    return (sp.Matrix([sp.diff(v, qi) for qi in q]), sp.Matrix([sp.diff(v, xi) for xi in x]))


@dataclass(frozen=True)
class VirtualWorkTerms:
    """The terms of tau = I_b q-ddot + dV/dq + J^T (m_nt X-ddot + dV/dX) (3,) each."""

    xdd: sp.Matrix
    dv_dq: sp.Matrix
    dv_dx: sp.Matrix
    tau: sp.Matrix


def virtual_work_terms(prog: Program, lm: LumpedMasses, ct: kinematics.ClosureTerms,
                       qd: sp.Matrix, qdd: sp.Matrix) -> VirtualWorkTerms:
    """tau = I_b q-ddot + dV/dq + J^T (m_nt X-ddot + dV/dX) (Codourey eq. 24) and its terms.

    X-ddot = S^-1 (bias - D q-ddot) (eq. 25) and J^T w = -D S^-T w: J itself is
    never formed, which makes this the cheapest form of eq. 24/27.
    """
    xdd = kinematics.plate_acceleration(prog, ct, qd, qdd)
    dv_dq, dv_dx = potential_gradients(lm, ct.q, ct.x)
    force = prog.define_matrix("F", lm.m_nt * xdd + dv_dx)
    jtf = kinematics.jacobian_transpose_times(prog, ct, "JtF", force)
    return VirtualWorkTerms(xdd, dv_dq, dv_dx,
                            prog.define_matrix("tau", lm.i_b * qdd + dv_dq + jtf))


def inverse_dynamics_virtual_work(prog: Program, lm: LumpedMasses, ct: kinematics.ClosureTerms,
                                  qd: sp.Matrix, qdd: sp.Matrix) -> sp.Matrix:
    """tau (3,) of ``virtual_work_terms``."""
    return virtual_work_terms(prog, lm, ct, qd, qdd).tau


def inverse_dynamics_sizes(prog: Program, lm: LumpedMasses, ct: kinematics.ClosureTerms,
                           qdd: sp.Matrix, t: VirtualWorkTerms) -> tuple[sp.Expr, sp.Matrix]:
    """(size, terms) of tau for ``closure_checks.cancellation_check``, 1-norms.

    size = max(|tau|, |M q-ddot|), M q-ddot = I_b q-ddot + m_nt J^T J q-ddot: the torque
    the commanded acceleration alone takes (a tau of 0 for a q-ddot that balances the
    weight is measured against it, as forward dynamics against M^-1 tau).  terms =
    |M q-ddot| + |c| + |dV/dq| + |J^T dV/dX|, c = m_nt J^T (X-ddot - J q-ddot): the
    scale the round-off model's K was measured on, with g's two terms apart (they
    cancel where the arms' weight balances the plate's).  J = -S^-1 D is formed here
    for the check only.
    """
    def norm1(v: sp.Matrix) -> sp.Expr:
        return sum(sp.Abs(e) for e in v)

    jac = kinematics.jacobian(prog, ct)
    jqdd = jac * qdd
    m_qdd = lm.i_b * qdd + lm.m_nt * jac.T * jqdd
    c = lm.m_nt * jac.T * (t.xdd - jqdd)
    size = sp.Max(norm1(t.tau), norm1(m_qdd))
    terms = norm1(m_qdd) + norm1(c) + norm1(t.dv_dq) + norm1(jac.T * t.dv_dx)
    return size, sp.Matrix([terms])


def inverse_dynamics(prog: Program, m: sp.Matrix, c: sp.Matrix, g: sp.Matrix,
                     qdd: sp.Matrix) -> sp.Matrix:
    """tau = M q-ddot + c + g (eq. 27), (3,)."""
    return prog.define_matrix("tau", m * qdd + c + g)
