"""The fourth axis of a four-axis Delta: the telescopic shaft and the tool rotation.

A fourth motor on the base, axis along z through the origin, turns the tool
flange on the plate about z through a telescopic shaft with a universal
joint at each end (IRB 360, RL5 four-axis).  The base joint sits at
B_s = (0, 0, h_shaft), the plate joint at the plate centre X.  The two
universal joints are in phase and both end axes are vertical, so the flange
angle is psi = q_4 exactly (the classic double-Cardan condition): the fourth
coordinate is kinematically independent of the other three.

Bodies (energies in J, from the geometry, not typed in):

* the upper tube, a uniform slender rod of mass m_u = m_shaft_upper and
  length l_u = l_shaft_upper hinged at B_s along the unit shaft direction
  u = (X - B_s) / |X - B_s|: centre G_u = B_s + u l_u / 2,
  T_u = m_u |G_u-dot|^2 / 2 + (1/12) m_u l_u^2 |u-dot|^2 / 2,
  V_u = m_u g G_u,z;
* the lower tube (m_l = m_shaft_lower, l_l = l_shaft_lower) hinged at X:
  centre G_l = X - u l_l / 2, T_l and V_l alike;
* the fourth axis: T_4 = (i_motor4 + i_tool) q_4-dot^2 / 2, V_4 = 0 (the
  flange, tool and payload turn about z with psi = q_4; the slender tubes
  have no inertia about their own axis, so their spin carries no energy).

The tubes' energies depend on (X, X-dot) only: they add to the rotary
model's energies in the six coordinates y = (q, X) of lagrange.py, and the
fourth coordinate decouples, M = diag(M_3, i_4), c_4 = g_4 = 0.  Worked out,
the shaft's metric on the plate is m_l 1 + kappa(L) (1 - u u^T) with
kappa = (m_u l_u^2 + m_l l_l^2) / (3 L^2) - m_l l_l / L, L = |X - B_s|; the
tests check the derived energies against that and against finite
differences, and the lower tube's transverse term
m_l ((1 - l_l/(2L))^2 + l_l^2/(12 L^2)) is positive, so the metric is
positive definite.  The direction u is undefined at L = 0.
"""

from __future__ import annotations

import dataclasses
import functools

import sympy as sp

from ..description.four_axis_params import FOUR_AXIS, FOUR_AXIS_PARAM_NAMES
from . import lagrange
from .descriptions import ROTARY
from .program import SINGULAR, TOL, UNREACHABLE, Check, Program
from .symbols import PARAMS, XD, Params, X

#: All nineteen parameter symbols of the four-axis Delta, in order (the rotary twelve
#: are the same symbols as ``symbols.PARAMS``); ``SHAFT.h_shaft`` etc. name the seven.
PARAMS4 = Params.of(FOUR_AXIS_PARAM_NAMES)
SHAFT = PARAMS4
#: The four-axis Delta as the derivation takes it: the rotary chains, nineteen parameters.
FOUR_AXIS_DESCRIPTION = dataclasses.replace(ROTARY, name="four_axis", parameters=FOUR_AXIS,
                                            params=PARAMS4)

# The fourth coordinate: q_4 (rad), its rates, its torque (N m) and psi = x_4 (rad).
Q4 = sp.Symbol("q3", real=True)
QD4 = sp.Symbol("qd3", real=True)
QDD4 = sp.Symbol("qdd3", real=True)
TAU4 = sp.Symbol("tau3", real=True)
PSI = sp.Symbol("x3", real=True)


def base_joint() -> sp.Matrix:
    """B_s = (0, 0, h_shaft), the shaft's universal joint on the base (3,), m."""
    return sp.Matrix([0, 0, SHAFT.h_shaft])


def shaft_vector(x: sp.Matrix) -> sp.Matrix:
    """d = X - B_s, from the base joint to the plate joint (3,), m."""
    return x - base_joint()


def shaft_direction(x: sp.Matrix) -> sp.Matrix:
    """u = d / |d|, the unit direction of the shaft (3,), raw SymPy in X."""
    d = shaft_vector(x)
    return d / sp.sqrt(d.dot(d))


def _rate(expr_vec: sp.Matrix) -> sp.Matrix:
    """Time derivative of a vector function of X alone: sum_c d(.)/dX_c X-dot_c."""
    return sp.Matrix([sum(sp.diff(e, xc) * xdc for xc, xdc in zip(X, XD)) for e in expr_vec])


def tube_energies(mass: sp.Symbol, length: sp.Symbol, centre: sp.Matrix,
                  centre_rate: sp.Matrix, u_rate: sp.Matrix) -> tuple[sp.Expr, sp.Expr]:
    """(T, V) of a uniform slender tube, J: T = m |G-dot|^2 / 2 + (m l^2 / 12) |u-dot|^2 / 2
    (translation of its centre G plus rotation about its transverse axes; none about
    its own axis), V = m g G_z."""
    kinetic = (mass * centre_rate.dot(centre_rate) / 2
               + mass * length ** 2 / 12 * u_rate.dot(u_rate) / 2)
    return kinetic, mass * PARAMS.g * centre[2]


def _tubes(u: sp.Matrix, u_rate: sp.Matrix, x: sp.Matrix
           ) -> tuple[tuple[sp.Expr, sp.Expr], tuple[sp.Expr, sp.Expr]]:
    """(T, V) of the upper tube (centre B_s + u l_u / 2, hinged at the base joint) and of
    the lower tube (centre X - u l_l / 2, hinged at the plate joint), for a shaft
    direction u and its rate."""
    s = SHAFT
    upper = tube_energies(s.m_shaft_upper, s.l_shaft_upper,
                          base_joint() + u * s.l_shaft_upper / 2,
                          u_rate * s.l_shaft_upper / 2, u_rate)
    lower = tube_energies(s.m_shaft_lower, s.l_shaft_lower, x - u * s.l_shaft_lower / 2,
                          XD - u_rate * s.l_shaft_lower / 2, u_rate)
    return upper, lower


def shaft_bodies() -> tuple[lagrange.Body, lagrange.Body]:
    """The two tubes as ``lagrange.Body`` in raw SymPy (u = d / sqrt(d.d)): the reference
    form, evaluated by the tests; kernels use ``shaft_energy_terms``."""
    u = shaft_direction(X)
    upper, lower = _tubes(u, _rate(u), X)
    return (lagrange.Body("shaft_upper", *upper), lagrange.Body("shaft_lower", *lower))


# The chain-rule form: d = X - B_s and w = 1 / |d| as symbols, dw/dd_c = -w^3 d_c.
_D = sp.Matrix([sp.Symbol(f"_sd{c}", real=True) for c in range(3)])
_W = sp.Symbol("_sw", positive=True)


def _d_dx(expr: sp.Expr, c: int) -> sp.Expr:
    """d expr(d, w) / dX_c = d expr / dd_c - w^3 d_c d expr / dw (d = X - B_s, w = 1/|d|)."""
    return sp.diff(expr, _D[c]) - _W ** 3 * _D[c] * sp.diff(expr, _W)


def _compact_rate(vec: sp.Matrix) -> sp.Matrix:
    """Time derivative of a vector function of (d, w): sum_c d(.)/dX_c X-dot_c."""
    return sp.Matrix([sum(_d_dx(e, c) * XD[c] for c in range(3)) for e in vec])


_U = sp.Matrix([sp.Symbol(f"_su{c}", real=True) for c in range(3)])


def _in_direction(expr: sp.Expr) -> sp.Expr:
    """expr(d, w) with d = u / w, reduced by |u| = 1 (every u_3^k, k >= 2, becomes
    u_3^(k-2) (1 - u_1^2 - u_2^2)): a polynomial in (u, w) with fewer terms than in (d, w)."""
    e = sp.expand(expr.xreplace({_D[c]: _U[c] / _W for c in range(3)}))
    rest = 1 - _U[0] ** 2 - _U[1] ** 2
    for _ in range(_MAX_DEGREE // 2):
        e = sp.expand(e.replace(lambda t: t.is_Pow and t.base == _U[2] and t.exp >= 2,
                                lambda t: _U[2] ** (t.exp - 2) * rest))
    if any(t.is_Pow and t.base == _U[2] for t in sp.preorder_traversal(e)):
        raise ValueError("the shaft's terms have u_3 to a power above the reduction's reach")
    return e


#: Highest power of u_3 the shaft's terms reach (|u|^2 w^2 appears up to the power 4).
_MAX_DEGREE = 10


@functools.lru_cache(maxsize=None)
def _raw_shaft_terms() -> tuple[sp.Matrix, tuple[sp.Matrix, ...], sp.Matrix]:
    """The shaft's metric on X (3, 3), its X-derivatives (three (3, 3)) and dV/dX (3,),
    derived in (d, w) and written as polynomials in (u, w) and the shaft parameters
    (cached)."""
    u = _D * _W
    (t_u, v_u), (t_l, v_l) = _tubes(u, _compact_rate(u), _D + base_joint())
    kinetic, potential = t_u + t_l, v_u + v_l
    a = sp.Matrix(3, 3, lambda i, j: sp.expand(sp.diff(kinetic, XD[i], XD[j])))
    if a.free_symbols & set(XD):
        raise ValueError("the shaft's kinetic energy is not quadratic in X-dot")
    da = tuple(a.applyfunc(lambda e, c=c: _in_direction(_d_dx(e, c))) for c in range(3))
    dv = sp.Matrix([_in_direction(_d_dx(potential, c)) for c in range(3)])
    return a.applyfunc(_in_direction), da, dv


def _pad(block: sp.Matrix) -> sp.Matrix:
    """A (3, 3) block on X as a (6, 6) matrix in y = (q, X), or a (3,) one as (6,)."""
    if block.shape[1] == 1:
        return sp.Matrix.vstack(sp.zeros(3, 1), block)
    return sp.diag(sp.zeros(3, 3), block)


def shaft_energy_terms(prog: Program, x: sp.Matrix) -> lagrange.EnergyTerms:
    """The shaft's A (6, 6), dA/dy_c (six (6, 6)) and dV/dy (6,) at plate position x, raw
    expressions over the program symbols w = 1 / |d| and u = d w, d = x - B_s
    (kg, kg/m, N)."""
    d = prog.define_matrix("sd", shaft_vector(x))
    w = prog.define("sw", 1 / sp.sqrt(d.dot(d)))
    env = dict(zip(_U, prog.define_matrix("su", d * w)))
    env[_W] = w
    a, da, dv = _raw_shaft_terms()
    zero = sp.zeros(6, 6)
    return lagrange.EnergyTerms(_pad(a.xreplace(env)),
                                (zero,) * 3 + tuple(_pad(m.xreplace(env)) for m in da),
                                _pad(dv.xreplace(env)))


def with_shaft(base: lagrange.EnergyModel) -> lagrange.EnergyModel:
    """``base`` (the rotary model's bodies) plus the two tubes of the shaft."""
    return lagrange.EnergyModel(
        f"{base.name} with the fourth-axis shaft", base.bodies, base.placeholders,
        base.parameters, description=FOUR_AXIS_DESCRIPTION, added_terms=shaft_energy_terms)


def fourth_axis_kinetic() -> sp.Expr:
    """T_4 = (i_motor4 + i_tool) q_4-dot^2 / 2 (J): rotor, gear, flange, tool, payload."""
    return (SHAFT.i_motor4 + SHAFT.i_tool) * QD4 ** 2 / 2


def fourth_axis_inertia(prog: Program) -> sp.Expr:
    """i_4 = d^2 T_4 / d q_4-dot^2 (kg m^2), the (4, 4) entry of M.

    Raises if T_4 couples q_4 to anything: its other second derivatives and its
    dependence on q_4 itself (which would give Coriolis terms) must vanish.
    """
    t4 = fourth_axis_kinetic()
    if sp.diff(t4, Q4) != 0 or t4.free_symbols & (set(X) | set(XD) | set(PARAMS.vec)):
        raise ValueError(f"T_4 = {t4} couples the fourth axis to the others")
    return prog.define("i_4", sp.diff(t4, QD4, 2))


def shaft_checks(prog: Program, x: sp.Matrix, direction: bool = True) -> list[Check]:
    """Checks of the shaft at plate position x: the telescope holds together,
    L <= l_u + l_l (UNREACHABLE: beyond it the shaft comes apart and psi = q_4 no
    longer holds), and, when ``direction`` (the kernel uses u), the plate joint is
    away from the base joint, L >= tol_singular l_b (SINGULAR: u = d / L is
    undefined at L = 0; the shaft's metric grows like 1 / L^2 and its derivatives
    like 1 / L^3, and d = X - B_s carries an error ~ eps |X|, so u carries a
    relative error ~ eps |X| / L: 2e-10 |X| / l_b at the threshold)."""
    s = SHAFT
    d = shaft_vector(x)
    l2 = prog.define("shaft_L2", d.dot(d))
    reach = s.l_shaft_upper + s.l_shaft_lower
    checks = [Check("shaft_reach", (reach ** 2 - l2,), 0.0, UNREACHABLE,
                    "the telescopic shaft holds together: |X - B_s| <= l_shaft_upper + "
                    "l_shaft_lower")]
    if direction:
        checks.append(Check("shaft_direction", (l2 - TOL.singular ** 2 * PARAMS.l_b ** 2,), 0.0,
                            SINGULAR, "the plate joint of the shaft is away from its base "
                            "joint: |X - B_s| / l_b >= tol_singular"))
    return checks
