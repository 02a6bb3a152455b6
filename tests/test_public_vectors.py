"""Every public test vector of the presets' sources (docs/model.md), against both the
NumPy and the C kernels (fixture ``impl``) and, as a check of the test itself,
against the independent reference.

Tolerance = half a unit of the last printed digit of each published number
(the numbers are rounded, so any correct implementation lies within it), plus
1e-9 of the value for the last bits of double arithmetic.  The inputs (q in
degrees, given exactly or to 6 decimals) carry no error that could reach the
printed digits: e.g. 5e-7 deg on q moves z of the RL5 by < 1e-8 m.
"""

from decimal import Decimal

import numpy as np
import pytest

import reference as ref
from conftest import ROBOT_BY_NAME

WILLIAMS = ROBOT_BY_NAME["irb360_like"]
TUTORIAL = ROBOT_BY_NAME["hobby_tutorial"]
RL5 = ROBOT_BY_NAME["autonox_rl5"]


def printed(*texts):
    """Published numbers as strings -> (values, tolerances from their digits)."""
    vals, tols = [], []
    for t in texts:
        d = Decimal(t)
        vals.append(float(d))
        tols.append(0.5 * 10.0 ** d.as_tuple().exponent + 1e-9 * abs(float(d)))
    return np.array(vals), np.array(tols)


def assert_printed(actual, texts, scale=1.0, what=""):
    want, tol = printed(*texts)
    got = np.asarray(actual, dtype=float).ravel() * scale
    err = np.abs(got - want)
    assert np.all(err <= tol), (
        f"{what}: got {np.array2string(got, precision=6)}, published {list(texts)}, "
        f"|error| {np.array2string(err, precision=3)} > tolerance {np.array2string(tol, precision=3)}")


WILLIAMS_FK = [
    ((0, 0, 0), ("0", "0", "-1064.45")),
    ((10, 20, 30), ("180.35", "108.14", "-1243.54")),
    ((-20.5, -20.5, -20.5), ("0", "0", "-900.32")),
    ((47.5, -11.6, 21.4), ("-499.94", "300.46", "-1099.83")),
]
WILLIAMS_J = ("-640.821", "356.249", "368.703", "11.948", "-594.025", "640.809",
              "-297.624", "-196.524", "-85.590")
TUTORIAL_FK = [
    ((0, 0, 0), ("0.000", "0.000", "-96.859")),
    ((10, 20, 30), ("16.328", "10.1168", "-148.1187")),
    ((-20, -20, -20), ("0.0000", "0.0000", "-72.0744")),
    ((30, -10, 45), ("-10.1289", "52.5446", "-149.021")),
]


def _zeros_like_row(texts):
    """A bare "0" of the table is an exact zero (symmetric pose): give it the
    precision of its row rather than a tolerance of 0.5 mm."""
    decimals = max(-Decimal(t).as_tuple().exponent for t in texts)
    return tuple(t if t != "0" else "0." + "0" * decimals for t in texts)


@pytest.mark.parametrize("q_deg, x_mm", WILLIAMS_FK)
def test_williams_fk(impl, q_deg, x_mm):
    x, status = impl.fk(WILLIAMS, np.radians(q_deg))
    assert status == impl.OK
    assert_printed(x, _zeros_like_row(x_mm), 1e3, f"{impl.backend} fk{q_deg} (mm)")


def test_williams_jacobian(impl):
    q = np.radians([10.0, 20.0, 30.0])
    x, status = impl.fk(WILLIAMS, q)
    assert status == impl.OK
    jac, status = impl.jacobian(WILLIAMS, q, x)
    assert status == impl.OK
    assert_printed(jac, WILLIAMS_J, 1e3, f"{impl.backend} J (mm/rad)")


@pytest.mark.parametrize("q_deg, x_mm", TUTORIAL_FK)
def test_tutorial_fk(impl, q_deg, x_mm):
    x, status = impl.fk(TUTORIAL, np.radians(q_deg))
    assert status == impl.OK
    assert_printed(x, x_mm, 1e3, f"{impl.backend} fk{q_deg} (mm)")


def test_tutorial_ik(impl):
    q, status = impl.ik(TUTORIAL, [0.0, 0.0, -0.200])
    assert status == impl.OK
    assert_printed(np.degrees(q), ("36.0678",) * 3, 1.0, f"{impl.backend} ik (deg)")


Q_RL5 = np.radians([5.327998] * 3)


def test_rl5_position(impl):
    x, status = impl.fk(RL5, Q_RL5)
    assert status == impl.OK
    assert_printed(x, ("0.000000", "0.000000", "-0.890273"), 1.0, f"{impl.backend} x (m)")


def test_rl5_mass_matrix(impl):
    x, status = impl.fk(RL5, Q_RL5)
    mass, status = impl.mass_matrix(RL5, Q_RL5, x)
    assert status == impl.OK
    diag = ("1.878450",) * 3
    off = ("-0.281332",) * 6
    assert_printed(np.diag(mass), diag, 1.0, f"{impl.backend} M diagonal")
    assert_printed(mass[~np.eye(3, dtype=bool)], off, 1.0, f"{impl.backend} M off-diagonal")


def test_rl5_lumped_quantities_in_the_kernel(impl):
    """m_nt and I_b as the kernel uses them: M = I_b 1 + m_nt JᵀJ (27a) is linear
    in (I_b, m_nt); least squares over the 9 entries with the kernel's own J."""
    x, _ = impl.fk(RL5, Q_RL5)
    mass, s1 = impl.mass_matrix(RL5, Q_RL5, x)
    jac, s2 = impl.jacobian(RL5, Q_RL5, x)
    assert s1 == s2 == impl.OK
    a = np.stack([np.eye(3).ravel(), (jac.T @ jac).ravel()], axis=1)
    (i_b, m_nt), *_ = np.linalg.lstsq(a, mass.ravel(), rcond=None)
    assert_printed([m_nt], ("4.644",), 1.0, f"{impl.backend} m_nt (kg)")
    assert_printed([i_b], ("1.006846",), 1.0, f"{impl.backend} I_b (kg m^2)")


# ---------------------------------------------------------------- the reference itself
def test_reference_reproduces_the_public_vectors():
    """The independent reference (Newton FK, thesis IK, FD Jacobian) meets every
    vector too, so that the other test modules can trust it."""
    for q_deg, x_mm in WILLIAMS_FK:
        assert_printed(ref.fk_newton(WILLIAMS, np.radians(q_deg)), _zeros_like_row(x_mm), 1e3,
                       f"reference Williams fk{q_deg}")
    for q_deg, x_mm in TUTORIAL_FK:
        assert_printed(ref.fk_newton(TUTORIAL, np.radians(q_deg)), x_mm, 1e3,
                       f"reference tutorial fk{q_deg}")
    q = np.radians([10.0, 20.0, 30.0])
    jac = ref.jacobian_fd(lambda qq: ref.fk_newton(WILLIAMS, qq), q, 1e-3)
    assert_printed(jac, WILLIAMS_J, 1e3, "reference J")
    assert_printed(np.degrees(ref.ik_thesis(TUTORIAL, [0, 0, -0.2])), ("36.0678",) * 3, 1.0,
                   "reference ik")
    assert_printed(ref.fk_newton(RL5, Q_RL5), ("0.000000", "0.000000", "-0.890273"), 1.0,
                   "reference RL5 x")
    m_nt, _, _, i_b = ref.lumped(RL5)
    assert_printed([m_nt, i_b], ("4.644", "1.006846"), 1.0, "reference lumped")
    jac = ref.jacobian_fd(lambda qq: ref.fk_newton(RL5, qq), Q_RL5, 1e-3)
    mass = i_b * np.eye(3) + m_nt * jac.T @ jac
    published = [("1.878450" if i == j else "-0.281332") for i in range(3) for j in range(3)]
    assert_printed(mass, published, 1.0, "reference M")
