"""The four-axis Delta's shaft as derived (generator/deltagen/shaft.py), checked numerically.

The reference is written here from the bodies' definitions alone: the tubes'
centres B_s + u l_u / 2 and X - u l_l / 2 and the direction u at X(t) = X +
t X-dot, their velocities by central differences in t, T = sum m |G-dot|^2 / 2
+ m l^2 |u-dot|^2 / 24, V = sum m g G_z.  The derived metric, its derivatives
and the potential gradient (the chain-rule form the kernels use) must give the
same numbers; so must the raw SymPy bodies and the closed form
m_l 1 + kappa (1 - u u^T) of the module docstring.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from conftest import FOUR_AXIS_ROBOTS, SHAFT_PARAM_NAMES, sample_states4
from deltagen.derivation import lagrange, shaft
from deltagen.derivation.symbols import XD, X

N = 25
SEED = 83
H_T = 1e-5   # central differences in time along X + t X-dot: the step moves X by H_T |X|
H_X = 1e-6   # relative step of the X derivatives


def _p(p4):
    return dict(zip(("g",), (p4[11],))) | dict(zip(SHAFT_PARAM_NAMES, p4[12:]))


def ref_direction(v, x):
    d = np.asarray(x, dtype=float) - np.array([0.0, 0.0, v["h_shaft"]])
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def ref_centres(v, x):
    """(G_upper, G_lower) (each (..., 3)) of the tubes at plate position x."""
    u = ref_direction(v, x)
    base = np.array([0.0, 0.0, v["h_shaft"]])
    return base + u * v["l_shaft_upper"] / 2, np.asarray(x) - u * v["l_shaft_lower"] / 2


def ref_kinetic(v, x, xd):
    """T of both tubes, every rate by central differences along X(t) = x + t xd."""
    h = H_T * np.linalg.norm(x) / np.linalg.norm(xd)

    def rate(f):
        return (f(x + h * xd) - f(x - h * xd)) / (2 * h)
    g_u = rate(lambda y: ref_centres(v, y)[0])
    g_l = rate(lambda y: ref_centres(v, y)[1])
    u_dot = rate(lambda y: ref_direction(v, y))
    spin = (v["m_shaft_upper"] * v["l_shaft_upper"] ** 2
            + v["m_shaft_lower"] * v["l_shaft_lower"] ** 2) / 24 * u_dot @ u_dot
    return 0.5 * v["m_shaft_upper"] * g_u @ g_u + 0.5 * v["m_shaft_lower"] * g_l @ g_l + spin


def ref_potential(v, x):
    g_u, g_l = ref_centres(v, x)
    return v["g"] * (v["m_shaft_upper"] * g_u[2] + v["m_shaft_lower"] * g_l[2])


@pytest.fixture(scope="module")
def derived():
    """The chain-rule form of shaft.py (polynomials in u and w = 1/|d|) as NumPy functions
    of (x, shaft parameters)."""
    syms = [sp.Symbol(n, real=True) for n in ("g",) + SHAFT_PARAM_NAMES]
    a, da, dv = shaft._raw_shaft_terms()
    d = sp.Matrix(X) - shaft.base_joint()
    env = dict(zip(shaft._U, d / sp.sqrt(d.dot(d))))
    env[shaft._W] = 1 / sp.sqrt(d.dot(d))
    args = list(X) + syms
    return {name: sp.lambdify(args, m.xreplace(env), "numpy")
            for name, m in (("A", a), ("dA0", da[0]), ("dA1", da[1]), ("dA2", da[2]),
                            ("dV", dv))}


def _eval(fn, x, v):
    return np.array(fn(*x, v["g"], *[v[n] for n in SHAFT_PARAM_NAMES]), dtype=float)


def _cases():
    for name, p4 in FOUR_AXIS_ROBOTS:
        _, xs, _, _ = sample_states4(p4, N, SEED)
        yield name, p4, xs[:, :3]


@pytest.mark.parametrize("name,p4,xs", list(_cases()), ids=[n for n, _ in FOUR_AXIS_ROBOTS])
def test_metric_is_the_tubes_kinetic_energy(derived, name, p4, xs):
    v = _p(p4)
    rng = np.random.default_rng(SEED)
    worst = 0.0
    for x in xs:
        xd = rng.uniform(-2.0, 2.0, 3)
        t_derived = 0.5 * xd @ _eval(derived["A"], x, v) @ xd
        t_ref = ref_kinetic(v, x, xd)
        worst = max(worst, abs(t_derived - t_ref) / t_ref)
    assert worst < 1e-8, f"{name}: T differs by {worst:.2e} (relative)"


@pytest.mark.parametrize("name,p4,xs", list(_cases()), ids=[n for n, _ in FOUR_AXIS_ROBOTS])
def test_metric_derivatives_and_potential_gradient(derived, name, p4, xs):
    v = _p(p4)
    for x in xs:
        step = H_X * np.linalg.norm(x)
        a_norm = np.linalg.norm(_eval(derived["A"], x, v))
        for c in range(3):
            e = np.eye(3)[c] * step
            fd = (_eval(derived["A"], x + e, v) - _eval(derived["A"], x - e, v)) / (2 * step)
            err = np.linalg.norm(_eval(derived[f"dA{c}"], x, v) - fd) / (a_norm / np.linalg.norm(x))
            assert err < 1e-6, f"{name}: dA/dX_{c} off by {err:.2e}"
        fd_v = np.array([(ref_potential(v, x + np.eye(3)[c] * step)
                          - ref_potential(v, x - np.eye(3)[c] * step)) / (2 * step)
                         for c in range(3)])
        dv = _eval(derived["dV"], x, v).reshape(3)
        assert np.linalg.norm(dv - fd_v) <= 1e-7 * np.linalg.norm(fd_v), (name, dv, fd_v)


@pytest.mark.parametrize("name,p4,xs", list(_cases()), ids=[n for n, _ in FOUR_AXIS_ROBOTS])
def test_metric_closed_form_and_definite(derived, name, p4, xs):
    """A = m_l 1 + kappa (1 - u u^T), kappa = (m_u l_u^2 + m_l l_l^2)/(3 L^2) - m_l l_l / L,
    and its smallest eigenvalue, m_l ((1 - l_l/(2L))^2 + l_l^2/(12 L^2)), is positive."""
    v = _p(p4)
    m_u, l_u, m_l, l_l = (v[n] for n in ("m_shaft_upper", "l_shaft_upper",
                                         "m_shaft_lower", "l_shaft_lower"))
    for x in xs:
        u = ref_direction(v, x)
        big_l = np.linalg.norm(x - np.array([0.0, 0.0, v["h_shaft"]]))
        kappa = (m_u * l_u ** 2 + m_l * l_l ** 2) / (3 * big_l ** 2) - m_l * l_l / big_l
        closed = m_l * np.eye(3) + kappa * (np.eye(3) - np.outer(u, u))
        a = _eval(derived["A"], x, v)
        assert np.allclose(a, closed, rtol=1e-12, atol=1e-12 * np.abs(closed).max()), name
        lowest = m_l * ((1 - l_l / (2 * big_l)) ** 2 + l_l ** 2 / (12 * big_l ** 2))
        assert np.min(np.linalg.eigvalsh(a)) >= min(m_l, lowest + m_u * l_u ** 2 / (
            3 * big_l ** 2)) * (1 - 1e-12)


def test_raw_bodies_give_the_chain_rule_form(derived):
    """The raw SymPy bodies (u = d / sqrt(d.d)) have the same metric and potential."""
    upper, lower = shaft.shaft_bodies()
    kinetic = upper.kinetic + lower.kinetic
    for body in (upper, lower):
        lagrange.check_body(body)
    syms = [sp.Symbol(n, real=True) for n in ("g",) + SHAFT_PARAM_NAMES]
    t_fn = sp.lambdify(list(X) + list(XD) + syms, kinetic, "numpy")
    v_fn = sp.lambdify(list(X) + syms, upper.potential + lower.potential, "numpy")
    name, p4 = FOUR_AXIS_ROBOTS[5]
    v = _p(p4)
    pv = [v["g"], *[v[n] for n in SHAFT_PARAM_NAMES]]
    rng = np.random.default_rng(SEED)
    for x in sample_states4(p4, N, SEED)[1][:, :3]:
        xd = rng.uniform(-2.0, 2.0, 3)
        t_raw = t_fn(*x, *xd, *pv)
        assert abs(t_raw - 0.5 * xd @ _eval(derived["A"], x, v) @ xd) <= 1e-12 * t_raw
        assert abs(v_fn(*x, *pv) - ref_potential(v, x)) <= 1e-12 * abs(ref_potential(v, x))


def test_fourth_axis_inertia_is_the_sum_and_refuses_coupling(monkeypatch):
    from deltagen.derivation.program import Program
    prog = Program()
    i4 = shaft.fourth_axis_inertia(prog)
    (sym, expr), = prog.steps
    assert i4 == sym and sp.simplify(expr - shaft.SHAFT.i_motor4 - shaft.SHAFT.i_tool) == 0
    monkeypatch.setattr(shaft, "fourth_axis_kinetic",
                        lambda: shaft.SHAFT.i_tool * (shaft.QD4 + XD[0]) ** 2 / 2)
    with pytest.raises(ValueError, match="couples"):
        shaft.fourth_axis_inertia(Program())
