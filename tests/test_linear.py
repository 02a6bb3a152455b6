"""The linear Delta's kernels (delta_linear_model.py) against the independent reference
(linear_reference.py) and against finite differences, on every canonical linear robot.

Kinematics: ik against the reference's closed form, fk against Newton, ik(fk(q)) = q,
J against differences of fk, J^-1 J = 1, J-dot q-dot against the second difference
of fk along q-dot.  Dynamics: M from the kinetic energy, g from the potential
energy, c from Lagrange's equations by differences of M, C q-dot = c, M-dot - 2C
skew, tau = M q-ddot + c + g, forward dynamics inverts it, the regressor, the
forearm forces balance the plate, control_terms equals the separate kernels.
"""

import numpy as np
import pytest

import linear_reference as lref
from conftest import sample_linear_states

N = 24
SEED = 5


def _states(p):
    return sample_linear_states(p, N, SEED)


def _rel(a, b):
    """max over states of ||a - b|| / ||b|| (last one or two axes)."""
    a, b = np.asarray(a), np.asarray(b)
    axes = tuple(range(1, a.ndim))
    return float(np.max(np.sqrt(np.sum((a - b) ** 2, axis=axes))
                        / np.sqrt(np.sum(b ** 2, axis=axes))))


def test_ik_fk_match_the_reference_and_invert_each_other(linear_model, linear_robot):
    _, p = linear_robot
    q, x, _, _ = _states(p)
    l_b = p[2]
    q_ik, status = linear_model.ik_with_status(p, x)
    assert np.all(status == linear_model.OK)
    assert np.max(np.abs(q_ik - q)) < 1e-13 * max(l_b, np.abs(q).max())
    x_fk, status = linear_model.fk_with_status(p, q)
    assert np.all(status == linear_model.OK)
    assert np.max(np.abs(x_fk - x)) < 1e-12 * l_b
    assert np.max(np.abs(x_fk - lref.fk_newton(p, q))) < 1e-12 * l_b
    assert np.max(np.abs(linear_model.ik(p, x_fk) - q)) < 1e-12 * l_b


def test_carriages_sit_above_the_plate_on_forearms_of_length_l_b(linear_model, linear_robot):
    _, p = linear_robot
    q, x, _, _ = _states(p)
    s = lref.s_vectors(p, q, linear_model.fk(p, q))
    assert np.all(s[..., 2] < 0.0)
    assert np.max(np.abs(np.linalg.norm(s, axis=-1) - p[2])) < 1e-12 * p[2]


def test_jacobian_is_the_derivative_of_fk(linear_model, linear_robot):
    _, p = linear_robot
    q, x, _, _ = _states(p)
    jac = linear_model.jacobian(p, q, x)
    assert _rel(jac, lref.jacobian_fd(p, q)) < 1e-8
    eye = linear_model.jacobian_inverse(p, q, x) @ jac
    assert np.max(np.abs(eye - np.eye(3))) < 1e-10


def test_jdot_qdot_is_the_second_derivative_of_fk_along_qdot(linear_model, linear_robot):
    _, p = linear_robot
    q, x, qd, _ = _states(p)

    def second(h):
        return (linear_model.fk(p, q + h * qd) - 2 * x + linear_model.fk(p, q - h * qd)) / h ** 2
    want = (4.0 * second(2e-3) - second(4e-3)) / 3.0     # Richardson: O(h^4)
    assert _rel(linear_model.jdot_qdot(p, q, x, qd), want) < 1e-6


def test_mass_matrix_is_the_kinetic_energy(linear_model, linear_robot):
    """q-dot^T M q-dot / 2 = m_c |q-dot|^2 / 2 + m_nt |X-dot|^2 / 2 (X-dot by differences)."""
    _, p = linear_robot
    q, x, qd, _ = _states(p)
    m = linear_model.mass_matrix(p, q, x)
    assert np.allclose(m, np.swapaxes(m, -1, -2), rtol=0, atol=0)
    assert np.all(np.linalg.eigvalsh(m) > 0)
    energy = 0.5 * np.einsum("ni,nij,nj->n", qd, m, qd)
    want = lref.kinetic_energy(p, q, qd)
    assert np.max(np.abs(energy - want) / want) < 1e-8


def _potential(p, q):
    return lref.potential_energy(p, q, lref.fk_newton(p, q)[..., 2])


def test_gravity_is_the_gradient_of_the_potential_energy(linear_model, linear_robot):
    _, p = linear_robot
    q, x, _, _ = _states(p)
    h = 1e-5 * p[2]
    want = np.stack([(_potential(p, q + h * e) - _potential(p, q - h * e)) / (2 * h)
                     for e in np.eye(3)], axis=-1)
    assert _rel(linear_model.gravity(p, q, x), want) < 1e-7


def _mass_along(model, p, q, direction, h):
    """M at q +- h direction (x from fk), for differences of M."""
    plus, minus = q + h * direction, q - h * direction
    return (model.mass_matrix(p, plus, model.fk(p, plus)),
            model.mass_matrix(p, minus, model.fk(p, minus)))


def test_coriolis_follows_from_lagrange_and_is_in_christoffel_form(linear_model, linear_robot):
    """c_i = (M-dot q-dot)_i - q-dot^T (dM/dq_i) q-dot / 2; C q-dot = c; M-dot - 2C skew."""
    _, p = linear_robot
    q, x, qd, _ = _states(p)
    h = 1e-5 * p[2]
    m_plus, m_minus = _mass_along(linear_model, p, q, qd, h)
    m_dot = (m_plus - m_minus) / (2 * h)
    grad = []
    for e in np.eye(3):
        a, b = _mass_along(linear_model, p, q, np.broadcast_to(e, q.shape), h)
        grad.append(np.einsum("ni,nij,nj->n", qd, (a - b) / (2 * h), qd))
    want = np.einsum("nij,nj->ni", m_dot, qd) - 0.5 * np.stack(grad, axis=-1)
    c = linear_model.coriolis(p, q, x, qd)
    assert _rel(c, want) < 1e-6
    cmat = linear_model.coriolis_matrix(p, q, x, qd)
    assert _rel(np.einsum("nij,nj->ni", cmat, qd), c) < 1e-12
    skew = m_dot - 2 * cmat
    scale = np.max(np.abs(m_dot), axis=(1, 2))
    assert np.max(np.abs(skew + np.swapaxes(skew, 1, 2)), axis=(1, 2)).max() < 1e-7 * scale.max()


def test_inverse_and_forward_dynamics_agree_with_the_terms(linear_model, linear_robot):
    _, p = linear_robot
    q, x, qd, qdd = _states(p)
    m = linear_model.mass_matrix(p, q, x)
    terms = linear_model.coriolis(p, q, x, qd) + linear_model.gravity(p, q, x)
    tau = linear_model.inverse_dynamics(p, q, qd, qdd)
    assert _rel(tau, np.einsum("nij,nj->ni", m, qdd) + terms) < 1e-12
    assert _rel(linear_model.forward_dynamics(p, q, qd, tau), qdd) < 1e-11
    x_c, jac, m_c, c_c, g_c = linear_model.control_terms(p, q, qd)
    for got, want in ((x_c, x), (jac, linear_model.jacobian(p, q, x)), (m_c, m),
                      (c_c, linear_model.coriolis(p, q, x, qd)),
                      (g_c, linear_model.gravity(p, q, x))):
        assert _rel(got, want) < 1e-12


def test_regressor_times_the_base_parameters_is_tau(linear_model, linear_robot):
    _, p = linear_robot
    q, _, qd, qdd = _states(p)
    y = linear_model.regressor(p, q, qd, qdd)
    assert y.shape == (N, 3, 2)
    tau = linear_model.inverse_dynamics(p, q, qd, qdd)
    assert _rel(y @ np.array(lref.lumped(p)), tau) < 1e-12


def test_forearm_forces_accelerate_the_plate(linear_model, linear_robot):
    """Sum_i f_i (C_i - B_i) / l_b - m_nt g e_z = m_nt X-ddot, X-ddot = J q-ddot + J-dot q-dot."""
    _, p = linear_robot
    q, x, qd, qdd = _states(p)
    f = linear_model.forearm_force(p, q, qd, qdd)
    pull = -lref.s_vectors(p, q, x) / p[2]
    _, m_nt = lref.lumped(p)
    net = np.einsum("ni,nij->nj", f, pull) - m_nt * p[8] * np.array([0.0, 0.0, 1.0])
    xdd = (np.einsum("nij,nj->ni", linear_model.jacobian(p, q, x), qdd)
           + linear_model.jdot_qdot(p, q, x, qd))
    assert _rel(net, m_nt * xdd) < 1e-10


def _energy(model, p, q, qd):
    x = model.fk(p, q)
    kinetic = 0.5 * np.einsum("...i,...ij,...j->...", qd, model.mass_matrix(p, q, x), qd)
    return kinetic + lref.potential_energy(p, q, x[..., 2])


def test_energy_balance_along_a_forward_dynamics_simulation(linear_model, linear_robot):
    """Constant forces tau: E(t) - E(0) = tau . (q(t) - q(0)) (dE/dt = q-dot^T tau),
    RK4 with 1 ms steps over 0.2 s from the sampled states."""
    _, p = linear_robot
    q, _, qd, _ = _states(p)
    q, qd = q[:6].copy(), qd[:6].copy()
    x = linear_model.fk(p, q)
    tau = linear_model.gravity(p, q, x) * 1.05 + 0.1 * p[8] * sum(lref.lumped(p))
    e0, q0 = _energy(linear_model, p, q, qd), q.copy()

    def rate(state):
        pos, vel = state
        return vel, linear_model.forward_dynamics(p, pos, vel, tau)
    dt = 1e-3
    for _ in range(200):
        k1 = rate((q, qd))
        k2 = rate((q + dt / 2 * k1[0], qd + dt / 2 * k1[1]))
        k3 = rate((q + dt / 2 * k2[0], qd + dt / 2 * k2[1]))
        k4 = rate((q + dt * k3[0], qd + dt * k3[1]))
        q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        qd = qd + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    alive = np.all(np.isfinite(q), axis=-1)
    assert alive.sum() >= 3, "the simulation left the workspace everywhere"
    work = np.sum(tau * (q - q0), axis=-1)
    change = _energy(linear_model, p, q, qd) - e0
    scale = np.abs(work) + np.abs(e0 - lref.potential_energy(p, q0, x[..., 2])) + 1e-12
    assert np.max(np.abs(change - work)[alive] / scale[alive]) < 1e-7


@pytest.mark.parametrize("kernel,inputs", [
    ("inverse_dynamics", ("q", "qd", "qdd")), ("forward_dynamics", ("q", "qd", "tau"))])
def test_derivative_kernels_are_the_differences_of_their_base(linear_model, linear_robot,
                                                              kernel, inputs):
    _, p = linear_robot
    q, _, qd, qdd = _states(p)
    pool = {"q": q, "qd": qd, "qdd": qdd, "tau": linear_model.inverse_dynamics(p, q, qd, qdd)}
    args = [pool[n] for n in inputs]
    base = getattr(linear_model, kernel)
    got = getattr(linear_model, kernel + "_derivatives")(p, *args)
    assert got.shape == (N, 3, 3, 3)
    for k in range(3):
        h = 1e-6 * max(1.0, float(np.abs(args[k]).max()))
        cols = []
        for e in np.eye(3):
            plus = [a + h * e if j == k else a for j, a in enumerate(args)]
            minus = [a - h * e if j == k else a for j, a in enumerate(args)]
            cols.append((base(p, *plus) - base(p, *minus)) / (2 * h))
        want = np.stack(cols, axis=-1)
        assert _rel(got[:, k], want) < 1e-6, (kernel, inputs[k])
