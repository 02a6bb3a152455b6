"""The four-axis Delta, prefix ``delta4``: the lumped rotary Delta plus the fourth axis.

State: q = (q_1, q_2, q_3, q_4) (rad), plate state x = (X, psi) (m, m, m, rad)
with psi = q_4 (shaft.py).  Every matrix is 4x4 and its first three rows and
columns are the rotary Delta's:

    J_4 = diag(J, 1),  J_4^-1 = diag(J^-1, 1),  J_4-dot q-dot = (J-dot q-dot, 0),
    M_4 = diag(M_3, i_4),  c_4 = (c_3, 0),  C_4 = diag(C_3, 0),  g_4 = (g_3, 0),
    tau_4 = (tau_3, i_4 q_4-ddot),  q_4-ddot = tau_4 / i_4,

with i_4 = i_motor4 + i_tool and (M_3, c_3, C_3, g_3, tau_3) the Lagrange
path (lagrange.py) of Codourey's lumped bodies (lagrange.lumped_energy_model)
plus the two tubes of the shaft.  The base is the lumped model because it is
the project's default (Codourey's model, eq. 27 and 34): with the shaft
massless, delta4's blocks are the default model's, and the shaft enters as
bodies whose energies are written once, so the same shaft would go onto the
rod model unchanged.  The zero blocks are derived, not assumed:
``shaft.fourth_axis_inertia`` raises if T_4 couples q_4 to the other
coordinates.
"""

from __future__ import annotations

import sympy as sp

from ..derivation import closure_checks, constrained, forces, kinematics, lagrange, shaft
from ..derivation.program import BAD_INPUT, TOL, Check, Program
from ..derivation.shaft import PSI, Q4, QD4, QDD4, TAU4
from ..derivation.symbols import PARAMS, QD, QDD, TAU, Q, X
from . import kernels
from .kernels import KernelDef, ModelSpec, Port

ENERGY = shaft.with_shaft(lagrange.lumped_energy_model())

PORTS4 = {
    "q": Port("q", (4,), "rad", "joint angles, q_4 the tool axis"),
    "x": Port("x", (4,), "m, rad", "plate state (X, psi) that goes with q (from fk)"),
    "x_target": Port("x", (4,), "m, rad", "plate state (X, psi) to reach"),
    "qd": Port("qd", (4,), "rad/s", "joint velocities"),
    "qdd": Port("qdd", (4,), "rad/s^2", "joint accelerations"),
    "tau": Port("tau", (4,), "N m", "motor torques"),
}
SYMBOLS4 = {"q": tuple(Q) + (Q4,), "x": tuple(X) + (PSI,), "x_target": tuple(X) + (PSI,),
            "qd": tuple(QD) + (QD4,), "qdd": tuple(QDD) + (QDD4,), "tau": tuple(TAU) + (TAU4,)}
X4_OUT = Port("x", (4,), "m, rad", "plate state (X, psi), plate below the elbows, psi = q_4")
J4_OUT = Port("J", (4, 4), "m/rad, 1", "(X-dot, psi-dot) = J q-dot, J = diag(J_3, 1)")
M4_OUT = Port("M", (4, 4), "kg m^2", "symmetric positive definite, diag(M_3, i_4)")
C4_OUT = Port("c", (4,), "N m", "C(q, q-dot) q-dot")
G4_OUT = Port("g", (4,), "N m", "holding torque dV/dq")


#: The derivative kernels' ports: [k][i][j] = d out_i / d in_k,j, k over the three state inputs.
DTAU4_PORT = Port("dtau", (3, 4, 4), "SI",
                  "[0] d tau/dq (N m/rad), [1] d tau/dq-dot (N m s/rad), [2] d tau/dq-ddot = M")
DQDD4_PORT = Port("dqdd", (3, 4, 4), "SI",
                  "[0] d q-ddot/dq (1/s^2), [1] d q-ddot/dq-dot (1/s), [2] d q-ddot/dtau = M^-1")


def diag4(block: sp.Matrix, last: sp.Expr) -> sp.Matrix:
    """diag(block, last) (4, 4) of a (3, 3) block, or (block, last) (4,) of a (3,) one."""
    if block.shape[1] == 1:
        return sp.Matrix.vstack(block, sp.Matrix([last]))
    return sp.diag(block, last)


def psi_check(prog: Program) -> Check:
    """psi handed in goes with q: |psi - q_4| <= tol_closure (1 + |q_4|) (BAD_INPUT)."""
    return Check("psi", (TOL.closure ** 2 * (1 + Q4 ** 2) - (PSI - Q4) ** 2,), 0.0, BAD_INPUT,
                 "psi goes with q: |psi - q_4| <= tol_closure (1 + |q_4|)")


def _at_x(prog: Program, checks: list[Check], direction: bool) -> list[Check]:
    """A (q, x) kernel's checks: psi first (BAD_INPUT, like the rotary closure check),
    then the rotary kernel's ``checks``, then the shaft's at x."""
    return [psi_check(prog)] + checks + shaft.shaft_checks(prog, X, direction)


def _ik(prog: Program):
    q, checks = kinematics.inverse_kinematics(prog, X)
    return diag4(q, PSI), checks + shaft.shaft_checks(prog, X, direction=False)


def _fk(prog: Program):
    x, checks = kinematics.forward_kinematics(prog, Q, shaft.FOUR_AXIS_DESCRIPTION)
    return diag4(x, Q4), checks + shaft.shaft_checks(prog, x, direction=False)


def _lifted(rotary_builder, last: sp.Expr, direction: bool = False):
    """A (q, x) kernel of the rotary model with diag4(its output, last) and the added checks."""
    def build(prog: Program):
        out, checks = rotary_builder(prog)
        return diag4(out, last), _at_x(prog, checks, direction)
    return build


def _measures(prog: Program):
    """The rotary measures and mu_shaft = |X - B_s| / l_b, 0 where u is undefined (4,)."""
    mu, checks = _ROTARY["singularity_measures"].build(prog)
    d = shaft.shaft_vector(X)
    mu_shaft = prog.define("mu_shaft", sp.sqrt(d.dot(d)) / PARAMS.l_b)
    return diag4(mu, mu_shaft), _at_x(prog, checks, direction=False)


def _energy_at_x(lagrange_builder, last_of):
    """A (q, x) dynamics kernel of the energy model; fourth entry ``last_of(i_4)``."""
    def build(prog: Program):
        out, checks = lagrange_builder(ENERGY, prog)
        return (diag4(out, last_of(shaft.fourth_axis_inertia(prog))),
                _at_x(prog, checks, True))
    return build


def _at_fk(prog: Program):
    """x = fk(q) with the rotary checks, the closure terms there, the shaft's checks at x,
    the energy terms and i_4: the start of every kernel that computes x itself."""
    ct, checks = lagrange.closure_at_fk(prog, shaft.FOUR_AXIS_DESCRIPTION)
    checks += shaft.shaft_checks(prog, ct.x, direction=True)
    return ct, checks, lagrange.energy_terms(prog, ENERGY, ct.x), shaft.fourth_axis_inertia(prog)


def _inverse_dynamics(prog: Program):
    """tau_4 = (G^T (A y-ddot + B y-dot + dV/dy), i_4 q_4-ddot)."""
    ct, checks, et, i4 = _at_fk(prog)
    return diag4(lagrange.inverse_dynamics(prog, et, ct, QDD), i4 * QDD4), checks


def _forward_dynamics(prog: Program):
    """q-ddot_4 = (constrained solve of the first three, tau_4 / i_4)."""
    ct, checks = lagrange.closure_at_fk(prog, shaft.FOUR_AXIS_DESCRIPTION)
    checks += shaft.shaft_checks(prog, ct.x, direction=True)
    qdd, more = lagrange.constrained_accelerations(ENERGY, prog, ct)
    i4 = shaft.fourth_axis_inertia(prog)
    return diag4(qdd, TAU4 * prog.define("inv_i_4", 1 / i4)), checks + more


def _forearm_force(prog: Program):
    """Axial forearm forces (3,): the rotary multipliers with the shaft's bodies."""
    ct, checks, et, _ = _at_fk(prog)
    return forces.forearm_forces(prog, et, ct, QDD), checks


def _control_terms(prog: Program):
    """(x_4, J_4, M_4, c_4, g_4) from one program; checks: fk's, type 2 at
    tol_parallel_fk, the shaft's at x, J's rank, M_3 definite (i_4 > 0 is a parameter rule)."""
    ct, checks, et, i4 = _at_fk(prog)
    jac = kinematics.jacobian(prog, ct)
    m = lagrange.mass_matrix(prog, et, jac)
    terms = (diag4(ct.x, Q4), diag4(jac, 1), diag4(m, i4),
             diag4(lagrange.coriolis(prog, et, ct), 0), diag4(lagrange.gravity(prog, et, ct), 0))
    return terms, checks + [closure_checks.rank_check(ct), constrained.mass_matrix_check(prog, m)]


_ROTARY = {k.name: k for k in kernels.LUMPED_KERNELS}
_EQ = "Codourey eq. 27 with the shaft's energies (lagrange.py, shaft.py)"


def _def(name: str, outputs: tuple[Port, ...], equation: str, doc: str, build) -> KernelDef:
    return KernelDef(name, _ROTARY[name].inputs, outputs, equation, doc, build)


KERNELS4: tuple[KernelDef, ...] = (
    _def("ik", (Port("q", (4,), "rad", "joint angles, elbows out; q_4 = psi"),),
         _ROTARY["ik"].equation, "Inverse kinematics: joint angles for the plate state (X, psi).",
         _ik),
    _def("fk", (X4_OUT,), _ROTARY["fk"].equation,
         "Forward kinematics: plate state (X, psi) for joint angles q.", _fk),
    _def("jacobian", (J4_OUT,), "Codourey eq. 12-13; psi = q_4",
         "Jacobian diag(J, 1), J = -(dPhi/dX)^-1 dPhi/dq.",
         _lifted(_ROTARY["jacobian"].build, sp.Integer(1))),
    _def("jacobian_inverse", (Port("Jinv", (4, 4), "rad/m, 1", "q-dot = J^-1 (X-dot, psi-dot)"),),
         "thesis eq. 2.3; psi = q_4", "Inverse Jacobian diag(J^-1, 1), without inverting J.",
         _lifted(_ROTARY["jacobian_inverse"].build, sp.Integer(1))),
    _def("singularity_measures",
         (Port("mu", (4,), "1", "[type 1, type 2, 1/(|J|_F |J^-1|_F) as the rotary Delta's, "
               "|X - B_s| / l_b (shaft direction)], 0 at a singularity"),),
         "Codourey eq. 12-13; shaft.py",
         "Distances to the serial, parallel and shaft singularities and the conditioning of J.",
         _measures),
    _def("jdot_qdot", (Port("a", (4,), "m/s^2, rad/s^2", "(X-ddot, psi-ddot) - J q-ddot"),),
         "Codourey eq. 14, 25; psi = q_4", "Velocity-product acceleration (J-dot q-dot, 0).",
         _lifted(_ROTARY["jdot_qdot"].build, sp.Integer(0))),
    _def("mass_matrix", (M4_OUT,), _EQ, "Mass matrix diag(G^T A G, i_motor4 + i_tool).",
         _energy_at_x(lagrange.build_mass_matrix, lambda i4: i4)),
    _def("coriolis", (C4_OUT,), _EQ, "Coriolis and centrifugal torques (C_3 q-dot, 0).",
         _energy_at_x(lagrange.build_coriolis, lambda i4: 0)),
    _def("coriolis_matrix",
         (Port("C", (4, 4), "N m s", "Christoffel form, C q-dot = c, M-dot - 2C skew"),),
         _EQ, "Christoffel-form C(q, q-dot) = diag(C_3, 0).",
         _energy_at_x(lagrange.build_coriolis_matrix, lambda i4: 0)),
    _def("gravity", (G4_OUT,), _EQ, "Gravity torque that holds the robot still, (g_3, 0).",
         _energy_at_x(lagrange.build_gravity, lambda i4: 0)),
    _def("inverse_dynamics", (Port("tau", (4,), "N m", "motor torques"),), _EQ,
         "Inverse dynamics tau = M q-ddot + c + g; computes x = fk(q) itself.",
         _inverse_dynamics),
    _def("forward_dynamics", (Port("qdd", (4,), "rad/s^2", "joint accelerations"),), _EQ,
         "Forward dynamics q-ddot = M^-1 (tau - c - g); computes x = fk(q) itself.",
         _forward_dynamics),
    _def("forearm_force", _ROTARY["forearm_force"].outputs,
         "thesis eq. 2.12 with the shaft's energies",
         "Axial force of each (massless) forearm, tension positive, with the shaft's inertia "
         "and weight on the plate; computes x = fk(q) itself.", _forearm_force),
    _def("control_terms", (X4_OUT, J4_OUT, M4_OUT, C4_OUT, G4_OUT), _EQ,
         "One control tick: x = fk(q) and, at (q, x), J, M, c and g as the separate kernels "
         "give them, from one pass.", _control_terms),
)


def delta4_model() -> ModelSpec:
    """The four-axis Delta (prefix ``delta4``, module ``delta4_model``)."""
    return ModelSpec(prefix="delta4", module="delta4_model",
                     title="Four-axis Delta: Codourey's lumped model with the tool axis and its "
                           "telescopic shaft",
                     kernels=tuple(kernels.build_kernel(k, shaft.FOUR_AXIS_DESCRIPTION, PORTS4, SYMBOLS4)
                                   for k in KERNELS4),
                     parameters=shaft.FOUR_AXIS_DESCRIPTION.parameters)
