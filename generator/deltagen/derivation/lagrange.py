"""Dynamics from energies through the closure: the general Lagrange path.

The thesis (rodriguez2012, eq. 2.4-2.14) writes Lagrange's equations with
multipliers in the six coordinates y = (q, X) (its theta_i is our -q_i, its
f_i our Phi_i):

    A(y) y-ddot + b(y, y-dot) + dV/dy = Q + Phi_y^T lambda,   Q = (tau, 0)     (2.4, 2.7, 2.9)

with T = 1/2 y-dot^T A y-dot the kinetic energy of all bodies, V their
potential energy and b_a = sum_bc Gamma_abc y-dot_b y-dot_c the Christoffel
terms of the metric A, Gamma_abc = 1/2 (dA_ab/dy_c + dA_ac/dy_b - dA_bc/dy_a).
The thesis solves the X rows for lambda (2.12) and substitutes it into the q
rows (2.13); its result (2.14) keeps X-ddot inside g and so lacks the
properties of a serial-robot model.  Here the closure is carried to the end:
with y-dot = G q-dot, G = [1; J] (6x3), y-ddot = G q-ddot + (0, J-dot q-dot),
and G^T Phi_y^T = (Phi_q + Phi_X J)^T = 0, the projection G^T removes lambda:

    tau = M q-ddot + C q-dot + g,   M = G^T A G,   g = G^T dV/dy,
    C = G^T (B G + A (0; J-dot)),   B_ab = sum_c Gamma_abc y-dot_c.

C is the Christoffel form of M (the pull-back of A's Christoffel symbols
through y(q) plus the second fundamental form A d^2y/dq^2), so M-dot - 2C is
skew-symmetric.  Every quantity is built on the kinematics' program symbols
(S, D, J, J-dot): nothing is expanded.  Units: N m, kg m^2, rad/s^2.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable, Mapping

import sympy as sp

from . import closure_checks, constrained, dynamics, kinematics
from .descriptions import ROTARY
from .family import RobotDescription
from .program import Check, Program
from .symbols import PARAMS, QD, QDD, TAU, XD, Q, X

#: The six coordinates y = (q, X) and their rates.
Y = tuple(Q) + tuple(X)
YD = tuple(QD) + tuple(XD)

ParameterMap = Callable[[Program], Mapping[sp.Symbol, sp.Expr]]


@dataclass(frozen=True)
class Body:
    """One body's energies: ``kinetic`` T(q, q-dot, X, X-dot) (J), a quadratic form in
    (q-dot, X-dot); ``potential`` V(q, X) (J).  Symbols: ``symbols.Q, QD, X, XD``,
    the parameters and the model's placeholders."""

    name: str
    kinetic: sp.Expr
    potential: sp.Expr


@dataclass(frozen=True)
class EnergyModel:
    """A robot described by its bodies' energies.

    ``placeholders`` are the symbols the energies are linear in (the base
    parameters of identification); ``parameters(prog)`` defines their values in
    terms of the robot parameters in a program and returns the map.
    ``description`` is the robot the bodies belong to (its closure and parameters).
    ``added_terms(prog, x)``, if given, returns the ``EnergyTerms`` of further
    bodies whose energies are differentiated by their own chain rule (the
    four-axis Delta's shaft, shaft.py: expanding its square roots the way
    ``metric`` expands the bodies' energies would cost a million operations)
    and is added to the bodies' terms.
    """

    name: str
    bodies: tuple[Body, ...]
    placeholders: tuple[sp.Symbol, ...]
    parameters: ParameterMap
    description: RobotDescription = ROTARY
    added_terms: Callable[[Program, sp.Matrix], "EnergyTerms"] | None = None


def point_velocity(point: sp.Matrix) -> sp.Matrix:
    """v = sum_c dp/dy_c y-dot_c of a point p(q, X) (3,), m/s."""
    return sp.Matrix([sum(sp.diff(e, y) * yd for y, yd in zip(Y, YD)) for e in point])


def _trig_reduce(expr: sp.Expr) -> sp.Expr:
    """Expand and replace sin(q_i)^2 by 1 - cos(q_i)^2 (so |b_i|^2 becomes l_a^2)."""
    expr = sp.expand(expr)
    for qi in Q:
        expr = sp.expand(expr.subs(sp.sin(qi) ** 2, 1 - sp.cos(qi) ** 2))
    return expr


def check_body(body: Body) -> None:
    """Raise ValueError naming the body if T is not a quadratic form in the rates
    or V depends on a rate."""
    rates = set(YD)
    if body.potential.free_symbols & rates:
        raise ValueError(f"body {body.name!r}: potential energy depends on "
                         f"{sorted(map(str, body.potential.free_symbols & rates))}")
    s = sp.Symbol("_scale", positive=True)
    scaled = body.kinetic.xreplace({r: s * r for r in rates})
    if sp.expand(scaled - s ** 2 * body.kinetic) != 0:
        raise ValueError(f"body {body.name!r}: kinetic energy {body.kinetic} is not a "
                         "homogeneous quadratic form in (q-dot, X-dot)")


def check_symbols(model: EnergyModel) -> None:
    """Raise ValueError naming the body and symbol if an energy uses a symbol other
    than q, q-dot, X, X-dot, the family's parameters and the model's placeholders."""
    known = set(Y) | set(YD) | set(model.description.params.vec) | set(model.placeholders)
    for body in model.bodies:
        for label, e in (("kinetic", body.kinetic), ("potential", body.potential)):
            unknown = sorted(map(str, e.free_symbols - known))
            if unknown:
                raise ValueError(f"body {body.name!r}: {label} energy uses unknown symbol(s) "
                                 f"{', '.join(unknown)}; known: q, qd, x, xd, the parameters "
                                 "and the placeholders")


def metric(model: EnergyModel) -> tuple[sp.Matrix, sp.Expr]:
    """A(y) = d^2 T / dy-dot^2 (6, 6) and V(y) of the whole robot, raw SymPy."""
    check_symbols(model)
    for body in model.bodies:
        check_body(body)
    kinetic = sum((b.kinetic for b in model.bodies), sp.Integer(0))
    potential = sum((b.potential for b in model.bodies), sp.Integer(0))
    a = sp.Matrix(6, 6, lambda i, j: _trig_reduce(sp.diff(kinetic, YD[i], YD[j])))
    return a, _trig_reduce(potential)


@dataclass(frozen=True)
class EnergyTerms:
    """A (6, 6), dA/dy_c (six (6, 6)), dV/dy (6,), at a program's (q, x)."""

    a: sp.Matrix
    da: tuple[sp.Matrix, ...]
    grad_v: sp.Matrix


@functools.lru_cache(maxsize=None)
def raw_energy_terms(model: EnergyModel) -> tuple[sp.Matrix, tuple[sp.Matrix, ...], sp.Matrix]:
    """A (6, 6), dA/dy_c (six (6, 6)) and dV/dy (6,) in (Q, X) and the placeholders (cached)."""
    a, v = metric(model)
    da = tuple(a.diff(y).applyfunc(sp.expand) for y in Y)
    return a, da, sp.Matrix([sp.diff(v, y) for y in Y])


def energy_terms(prog: Program, model: EnergyModel, x: sp.Matrix,
                 values: Mapping[sp.Symbol, sp.Expr] | None = None) -> EnergyTerms:
    """Metric, its derivatives and the potential gradient at (Q, x) as program symbols.

    ``values`` replaces the placeholders (default: ``model.parameters(prog)``);
    the regressor passes unit vectors here.
    """
    a_raw, da_raw, grad_raw = raw_energy_terms(model)
    if values is not None and model.added_terms is not None:
        raise ValueError(f"{model.name}: its added terms are not linear in the placeholders, "
                         "so the placeholders cannot be set on their own")
    if values is None:
        values = model.parameters(prog)
    subs = dict(values)
    subs.update(dict(zip(X, x)))
    a_raw, da_raw, grad_raw = (a_raw.xreplace(subs), [d.xreplace(subs) for d in da_raw],
                               grad_raw.xreplace(subs))
    if model.added_terms is not None:
        more = model.added_terms(prog, x)
        a_raw, grad_raw = a_raw + more.a, grad_raw + more.grad_v
        da_raw = [d + e for d, e in zip(da_raw, more.da)]
    a = prog.define_matrix("A", a_raw)
    da = tuple(prog.define_matrix(f"dA{c}", d) for c, d in enumerate(da_raw))
    return EnergyTerms(a, da, prog.define_matrix("dV", grad_raw))


def christoffel_matrix(prog: Program, et: EnergyTerms, yd: sp.Matrix) -> sp.Matrix:
    """B_ab = sum_c Gamma_abc y-dot_c, Gamma_abc = (dA_ab/dy_c + dA_ac/dy_b - dA_bc/dy_a)/2,
    so that B y-dot = b, the velocity-product terms of A y-ddot + b (6, 6), N s."""
    def entry(a: int, b: int) -> sp.Expr:
        return sum(((et.da[c][a, b] + et.da[b][a, c] - et.da[a][b, c]) / 2 * yd[c]
                    for c in range(6)), sp.Integer(0))
    return prog.define_matrix("B", sp.Matrix(6, 6, entry))


def _lift(jac: sp.Matrix) -> sp.Matrix:
    """G = [1; J] (6, 3): y-dot = G q-dot."""
    return sp.Matrix.vstack(sp.eye(3), jac)


def _quad(u: sp.Matrix, a: sp.Matrix, v: sp.Matrix) -> sp.Expr:
    """u^T A v, skipping zero entries."""
    return sum((u[i] * a[i, j] * v[j] for i in range(6) for j in range(6)
                if u[i] != 0 and v[j] != 0 and a[i, j] != 0), sp.Integer(0))


def project(prog: Program, ct: kinematics.ClosureTerms, name: str, f: sp.Matrix) -> sp.Matrix:
    """G^T f = f_q + J^T f_X for a 6-vector f (a generalised force), without forming J (3,)."""
    jtf = kinematics.jacobian_transpose_times(prog, ct, f"{name}_JtF", f[3:, 0])
    return prog.define_matrix(name, f[:3, 0] + jtf)


def mass_matrix(prog: Program, et: EnergyTerms, jac: sp.Matrix) -> sp.Matrix:
    """M = G^T A G (thesis 2.14 carried through the closure; Codourey eq. 34), symmetric (3, 3)."""
    g = _lift(jac)
    m = sp.zeros(3, 3)
    for i in range(3):
        for j in range(i, 3):
            m[i, j] = m[j, i] = prog.define(f"M_{i}{j}", _quad(g[:, i], et.a, g[:, j]))
    return m


def force_vector(prog: Program, et: EnergyTerms, yd: sp.Matrix, ydd: sp.Matrix,
                 gravity: bool = True) -> sp.Matrix:
    """F = A y-ddot + B y-dot (+ dV/dy): the left side of eq. 2.4 minus Phi_y^T lambda (6,)."""
    bmat = christoffel_matrix(prog, et, yd)
    f = et.a * ydd + bmat * yd
    if gravity:
        f += et.grad_v
    return prog.define_matrix("Fy", f)


def rates(prog: Program, ct: kinematics.ClosureTerms, qdd: sp.Matrix | None
           ) -> tuple[sp.Matrix, sp.Matrix]:
    """y-dot = (q-dot, J q-dot) and y-ddot = (q-ddot, X-ddot); q-ddot = None gives
    y-ddot = (0, J-dot q-dot), the velocity-product part."""
    xd = kinematics.plate_velocity(prog, ct, QD)
    bias = kinematics.velocity_bias(prog, ct, QD, xd)
    if qdd is None:
        qdd = sp.zeros(3, 1)
    rhs = sp.Matrix([bias[i] - ct.d[i] * qdd[i] for i in range(3)])
    xdd = ct.inv_s.solve(prog, "xdd", rhs)
    return sp.Matrix.vstack(QD, xd), sp.Matrix.vstack(qdd, xdd)


def coriolis(prog: Program, et: EnergyTerms, ct: kinematics.ClosureTerms) -> sp.Matrix:
    """c = G^T (B y-dot + A (0; J-dot q-dot)) = C(q, q-dot) q-dot (Codourey eq. 27b) (3,), N m."""
    yd, ydd = rates(prog, ct, None)
    return project(prog, ct, "c", force_vector(prog, et, yd, ydd, gravity=False))


def coriolis_matrix(prog: Program, et: EnergyTerms, ct: kinematics.ClosureTerms,
                    jac: sp.Matrix) -> sp.Matrix:
    """C = G^T (B G + A (0; J-dot)), the Christoffel form of M: C q-dot = c and
    M-dot - 2C skew-symmetric (3, 3), N m s."""
    jdot = kinematics.jacobian_rate(prog, ct, jac, QD)
    g = _lift(jac)
    yd = prog.define_matrix("yd", g * QD)
    bmat = christoffel_matrix(prog, et, yd)
    w = prog.define_matrix("W", bmat * g + et.a * sp.Matrix.vstack(sp.zeros(3, 3), jdot))
    return prog.define_matrix("C", g.T * w)


def gravity(prog: Program, et: EnergyTerms, ct: kinematics.ClosureTerms) -> sp.Matrix:
    """g = G^T dV/dy = dV/dq + J^T dV/dX, the holding torque (Codourey eq. 27c) (3,), N m."""
    return project(prog, ct, "g", et.grad_v)


def inverse_dynamics(prog: Program, et: EnergyTerms, ct: kinematics.ClosureTerms,
                     qdd: sp.Matrix) -> sp.Matrix:
    """tau = G^T (A y-ddot + B y-dot + dV/dy) = M q-ddot + c + g (3,), N m.

    y-ddot = (q-ddot, X-ddot) with X-ddot from the twice-differentiated closure
    (Codourey eq. 25); the mass matrix is never formed.
    """
    yd, ydd = rates(prog, ct, qdd)
    return project(prog, ct, "tau", force_vector(prog, et, yd, ydd))


def closure_multipliers(prog: Program, et: EnergyTerms, ct: kinematics.ClosureTerms,
                        qdd: sp.Matrix) -> sp.Matrix:
    """lambda = Phi_X^-T (A y-ddot + B y-dot + dV/dy)_X = (1/2) S^-T F_X (thesis eq. 2.12,
    with X-ddot = J q-ddot + J-dot q-dot) (3,), N/m."""
    yd, ydd = rates(prog, ct, qdd)
    f = force_vector(prog, et, yd, ydd)
    inv = ct.inv_s
    return prog.define_matrix("lam", (inv.adj.T * f[3:, 0]) * inv.inv_det / 2)


# ---------------------------------------------------------------- kernel builders
Built = tuple[sp.Matrix, list[Check]]


def closure_at_x(prog: Program, desc: RobotDescription = ROTARY
                 ) -> tuple[kinematics.ClosureTerms, list[Check]]:
    """Closure terms at the (q, x) inputs, with the residual and type-2 checks."""
    ct = kinematics.closure_terms(prog, Q, X, desc)
    return ct, closure_checks.closure_checks(prog, ct, serial=False, parallel=True, accuracy=2)


def closure_at_fk(prog: Program, desc: RobotDescription = ROTARY
                  ) -> tuple[kinematics.ClosureTerms, list[Check]]:
    """x = fk(q), then the closure terms there and the type-2 check."""
    x, checks = kinematics.forward_kinematics(prog, Q, desc)
    ct = kinematics.closure_terms(prog, Q, x, desc)
    checks += closure_checks.closure_checks(prog, ct, serial=False, parallel=True,
                                            residual=False, accuracy=2)
    return ct, checks


def build_mass_matrix(model: EnergyModel, prog: Program) -> Built:
    """Kernel body of M(q, x); M is checked positive definite."""
    ct, checks = closure_at_x(prog, model.description)
    et = energy_terms(prog, model, ct.x)
    m = mass_matrix(prog, et, kinematics.jacobian(prog, ct))
    return m, checks + [constrained.mass_matrix_check(prog, m)]


def build_coriolis(model: EnergyModel, prog: Program) -> Built:
    """Kernel body of c(q, x, q-dot)."""
    ct, checks = closure_at_x(prog, model.description)
    c = coriolis(prog, energy_terms(prog, model, ct.x), ct)
    return c, checks + [closure_checks.rank_check(ct)]


def build_coriolis_matrix(model: EnergyModel, prog: Program) -> Built:
    """Kernel body of C(q, x, q-dot)."""
    ct, checks = closure_at_x(prog, model.description)
    et = energy_terms(prog, model, ct.x)
    cmat = coriolis_matrix(prog, et, ct, kinematics.jacobian(prog, ct))
    return cmat, checks + [closure_checks.rank_check(ct)]


def build_gravity(model: EnergyModel, prog: Program) -> Built:
    """Kernel body of g(q, x)."""
    ct, checks = closure_at_x(prog, model.description)
    g = gravity(prog, energy_terms(prog, model, ct.x), ct)
    return g, checks + [closure_checks.rank_check(ct)]


def build_inverse_dynamics(model: EnergyModel, prog: Program) -> Built:
    """Kernel body of tau(q, q-dot, q-ddot), x = fk(q)."""
    ct, checks = closure_at_fk(prog, model.description)
    return inverse_dynamics(prog, energy_terms(prog, model, ct.x), ct, QDD), checks


def build_forward_dynamics(model: EnergyModel, prog: Program) -> Built:
    """Kernel body of q-ddot(q, q-dot, tau), x = fk(q): the constrained equations
    A y-ddot = (tau, 0) - B y-dot - dV/dy + C^T lambda, C y-ddot = -v, solved by the
    range-space method (constrained.py), which equals M^-1 (tau - c - g)."""
    ct, checks = closure_at_fk(prog, model.description)
    qdd, more = constrained_accelerations(model, prog, ct)
    return qdd, checks + more


def constrained_accelerations(model: EnergyModel, prog: Program, ct: kinematics.ClosureTerms
                              ) -> Built:
    """q-ddot (3,) at the closure terms ``ct`` from the constrained equations, and the
    checks of the solve (constrained.forward_dynamics)."""
    et = energy_terms(prog, model, ct.x)
    xd = kinematics.plate_velocity(prog, ct, QD)
    yd = sp.Matrix.vstack(QD, xd)
    bmat = christoffel_matrix(prog, et, yd)
    f = prog.define_matrix("Fy", sp.Matrix.vstack(TAU, sp.zeros(3, 1)) - bmat * yd - et.grad_v)
    v = kinematics.velocity_products(prog, ct, QD, xd)
    return constrained.forward_dynamics(prog, ct, et.a, f, v)


def build_control_terms(model: EnergyModel, prog: Program
                        ) -> tuple[tuple[sp.Matrix, ...], list[Check]]:
    """Kernel body of (x, J, M, c, g)(q, q-dot), x = fk(q): the separate kernels' terms
    from one program; checks: fk's, type 2 at tol_parallel_fk, J's rank, M definite."""
    ct, checks = closure_at_fk(prog, model.description)
    et = energy_terms(prog, model, ct.x)
    jac = kinematics.jacobian(prog, ct)
    m = mass_matrix(prog, et, jac)
    terms = (ct.x, jac, m, coriolis(prog, et, ct), gravity(prog, et, ct))
    return terms, checks + [closure_checks.rank_check(ct), constrained.mass_matrix_check(prog, m)]


DYNAMICS_BUILDERS: dict[str, Callable[[EnergyModel, Program], Built]] = {
    "mass_matrix": build_mass_matrix, "coriolis": build_coriolis,
    "coriolis_matrix": build_coriolis_matrix, "gravity": build_gravity,
    "inverse_dynamics": build_inverse_dynamics, "forward_dynamics": build_forward_dynamics,
}


# ---------------------------------------------------------------- Codourey's model as energies
I_B, M_NT, MB_RGB = sp.symbols("pi_I_b pi_m_nt pi_mb_rGb", real=True)


def _lumped_parameters(prog: Program) -> dict[sp.Symbol, sp.Expr]:
    lm = dynamics.lumped_masses(prog)
    return {I_B: lm.i_b, M_NT: lm.m_nt, MB_RGB: lm.mb_rgb}


def lumped_energy_model() -> EnergyModel:
    """Codourey's lumped model (section 4.4, eq. 29-33) as bodies: each arm
    T = I_b q-dot_i^2 / 2, V = -m_b r_Gb g sin q_i; the plate with m_nt,
    T = m_nt |X-dot|^2 / 2, V = m_nt g z.  Placeholders (I_b, m_nt, m_b r_Gb)."""
    g = PARAMS.g
    arms = tuple(Body(f"arm{i}", I_B * QD[i] ** 2 / 2, -MB_RGB * g * sp.sin(Q[i]))
                 for i in range(3))
    plate = Body("plate", M_NT * XD.dot(XD) / 2, M_NT * g * X[2])
    return EnergyModel("lumped", arms + (plate,), (I_B, M_NT, MB_RGB), _lumped_parameters)
