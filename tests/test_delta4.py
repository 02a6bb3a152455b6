"""The four-axis Delta, generated/python/delta4_model.py, against the independent reference.

reference4.py writes the robot's energies from the bodies' definitions and
differentiates everything numerically; here every kernel is held against it:

* J, J^-1 and J-dot q-dot against central differences of the reference FK;
* M against the polarised reference kinetic energy, g against dV/dq;
* c against Lagrange's velocity terms d/dt(M) q-dot - dT/dq by differences;
* C q-dot = c and M-dot - 2C skew-symmetric (M-dot by differences along q-dot);
* tau = M q-ddot + c + g, forward dynamics inverts it, control_terms = the separate
  kernels, the derivative kernels against differences of the dynamics;
* with the shaft massless the first 3x3 blocks are the rotary model's
  (generated/python/delta_model.py); with masses the difference is the shaft's
  own J^T A_s J and J^T dV_s/dX, from its energy alone;
* a simulated trajectory keeps dE/dt = q-dot^T tau.
"""

from __future__ import annotations

import numpy as np
import pytest

import reference as ref
import reference4 as ref4
from conftest import FOUR_AXIS_ROBOTS, massless_shaft, sample_states4

N = 40
SEED = 2026


def states(p4, n=N):
    return sample_states4(p4, n, SEED)


def rel(a, b):
    """Worst normwise relative difference over the states (last two axes or last axis)."""
    a, b = np.asarray(a), np.asarray(b)
    axes = tuple(range(1, a.ndim))
    return float(np.max(np.sqrt(np.sum((a - b) ** 2, axis=axes) / np.sum(b ** 2, axis=axes))))


def test_fk_and_ik_are_the_reference(model4, robot4):
    name, p4 = robot4
    q, x, _, _ = states(p4)
    assert np.max(np.abs(model4.fk(p4, q) - ref4.fk4(p4, q))) < 1e-9 * p4[3], name
    assert np.array_equal(model4.fk(p4, q)[:, 3], q[:, 3]), "psi = q_4 exactly"
    assert np.max(np.abs(model4.ik(p4, x) - q)) < 1e-9, name


def test_jacobians_against_differences(model4, robot4):
    name, p4 = robot4
    q, x, qd, _ = states(p4)
    jac = model4.jacobian(p4, q, x)
    assert rel(jac[:, :3, :3], ref4.jacobian_fd4(p4, q)) < 1e-8, name
    assert np.array_equal(jac[:, 3], np.tile([0.0, 0.0, 0.0, 1.0], (N, 1)))
    assert np.array_equal(jac[:, :3, 3], np.zeros((N, 3)))
    eye = np.einsum("nij,njk->nik", model4.jacobian_inverse(p4, q, x), jac)
    assert np.max(np.abs(eye - np.eye(4))) < 1e-10, name
    # X-ddot along q(t) = q + t q-dot: d^2/dt^2 fk = J-dot q-dot (q-ddot = 0)
    acc = ref.central_diff(lambda qq: ref4.fk4(p4, qq), q, qd, 1e-4, order=2)
    assert rel(model4.jdot_qdot(p4, q, x, qd), acc) < 1e-6, name


def test_mass_matrix_and_gravity_against_the_energies(model4, robot4):
    name, p4 = robot4
    q, x, _, _ = states(p4, 15)
    mass = model4.mass_matrix(p4, q, x)
    assert rel(mass, ref4.mass_matrix4(p4, q)) < 1e-7, name
    assert rel(model4.gravity(p4, q, x), ref4.gravity4(p4, q)) < 1e-7, name


def test_coriolis_against_lagranges_equations(model4, robot4):
    """c = M-dot q-dot - (1/2) d(q-dot^T M q-dot)/dq at fixed q-dot (Lagrange's velocity
    terms of T = q-dot^T M q-dot / 2), differences of the kernel's M, which
    test_mass_matrix_and_gravity_against_the_energies holds against the reference
    (differentiating the reference itself twice would amplify its Newton-FK noise)."""
    name, p4 = robot4
    q, x, qd, _ = states(p4, 15)

    def mass(qq):
        return model4.mass_matrix(p4, qq, model4.fk(p4, qq))
    h = 1e-4
    m_dot = ref.central_diff(mass, q, qd, h)
    dt_dq = np.stack([ref.central_diff(lambda qq: 0.5 * np.einsum("ni,nij,nj->n", qd, mass(qq),
                                                                    qd), q, e, h)
                      for e in np.eye(4)], axis=-1)
    c_ref = np.einsum("nij,nj->ni", m_dot, qd) - dt_dq
    assert rel(model4.coriolis(p4, q, x, qd), c_ref) < 1e-8, name


def test_christoffel_form(model4, robot4):
    name, p4 = robot4
    q, x, qd, _ = states(p4)
    cmat = model4.coriolis_matrix(p4, q, x, qd)
    assert rel(np.einsum("nij,nj->ni", cmat, qd), model4.coriolis(p4, q, x, qd)) < 1e-12
    h = 1e-6
    qp, qm = q + h * qd, q - h * qd
    m_dot = (model4.mass_matrix(p4, qp, model4.fk(p4, qp))
             - model4.mass_matrix(p4, qm, model4.fk(p4, qm))) / (2 * h)
    skew = m_dot - 2 * cmat
    sym = skew + np.swapaxes(skew, 1, 2)
    ratio = np.linalg.norm(sym, axis=(1, 2)) / np.linalg.norm(skew, axis=(1, 2))
    assert np.max(ratio) < 1e-7, f"{name}: M-dot - 2C is not skew-symmetric"
    assert np.all(cmat[:, 3] == 0) and np.all(cmat[:, :, 3] == 0)


def test_inverse_and_forward_dynamics(model4, robot4):
    name, p4 = robot4
    q, x, qd, qdd = states(p4)
    tau = model4.inverse_dynamics(p4, q, qd, qdd)
    parts = (np.einsum("nij,nj->ni", model4.mass_matrix(p4, q, x), qdd)
             + model4.coriolis(p4, q, x, qd) + model4.gravity(p4, q, x))
    assert rel(tau, parts) < 1e-11, name
    assert rel(model4.forward_dynamics(p4, q, qd, tau), qdd) < 1e-9, name
    i4 = p4[12] + p4[13]
    assert np.allclose(tau[:, 3], i4 * qdd[:, 3], rtol=1e-14, atol=0), name


def test_control_terms_are_the_separate_kernels(model4, robot4):
    name, p4 = robot4
    q, x, qd, _ = states(p4)
    xx, jac, mass, c, g = model4.control_terms(p4, q, qd)
    for got, want in ((xx, model4.fk(p4, q)), (jac, model4.jacobian(p4, q, x)),
                      (mass, model4.mass_matrix(p4, q, x)), (c, model4.coriolis(p4, q, x, qd)),
                      (g, model4.gravity(p4, q, x))):
        assert rel(got, want) < 1e-12, name


def _fd_derivatives(kernel, p4, args, h=1e-6):
    """(n, 3, 4, 4): [k][i][j] = d kernel_i / d args[k]_j by central differences."""
    out = np.empty(args[0].shape[:1] + (3, 4, 4))
    for k in range(3):
        for j in range(4):
            plus, minus = list(args), list(args)
            plus[k], minus[k] = args[k] + h * np.eye(4)[j], args[k] - h * np.eye(4)[j]
            out[:, k, :, j] = (kernel(p4, *plus) - kernel(p4, *minus)) / (2 * h)
    return out


def test_derivative_kernels_against_differences(model4):
    name, p4 = FOUR_AXIS_ROBOTS[1]
    q, _, qd, qdd = states(p4, 8)
    tau = model4.inverse_dynamics(p4, q, qd, qdd)
    d_tau = model4.inverse_dynamics_derivatives(p4, q, qd, qdd)
    assert rel(d_tau, _fd_derivatives(model4.inverse_dynamics, p4, [q, qd, qdd])) < 1e-7
    d_qdd = model4.forward_dynamics_derivatives(p4, q, qd, tau)
    assert rel(d_qdd, _fd_derivatives(model4.forward_dynamics, p4, [q, qd, tau])) < 1e-7


def test_massless_shaft_gives_the_rotary_model(model4, model, robot4):
    """Shaft massless: the first 3x3 blocks are delta_model's; i_4 only sets M_44."""
    name, p4 = robot4
    q, x, qd, qdd = states(p4)
    bare = massless_shaft(p4, i4=0.7)
    p = p4[:12]
    q3, x3, qd3, qdd3 = q[:, :3], x[:, :3], qd[:, :3], qdd[:, :3]
    assert rel(model4.mass_matrix(bare, q, x)[:, :3, :3], model.mass_matrix(p, q3, x3)) < 1e-12
    assert rel(model4.coriolis(bare, q, x, qd)[:, :3], model.coriolis(p, q3, x3, qd3)) < 1e-11
    assert rel(model4.gravity(bare, q, x)[:, :3], model.gravity(p, q3, x3)) < 1e-12
    assert rel(model4.inverse_dynamics(bare, q, qd, qdd)[:, :3],
               model.inverse_dynamics(p, q3, qd3, qdd3)) < 1e-11
    assert rel(model4.forearm_force(bare, q, qd, qdd), model.forearm_force(p, q3, qd3, qdd3)) < 1e-10
    assert np.allclose(model4.mass_matrix(bare, q, x)[:, 3, 3], 0.7, rtol=1e-15)
    heavier = massless_shaft(p4, i4=5.0)
    diff = model4.mass_matrix(heavier, q, x) - model4.mass_matrix(bare, q, x)
    assert np.allclose(diff[:, 3, 3], 4.3, rtol=1e-14) and np.all(diff[:, :3, :] == 0)


def test_shaft_contribution_is_its_own_energy(model4, robot4):
    """With masses: M_3 - M_3(massless) = J^T A_s J and g_3 - g_3(massless) = J^T dV_s/dX,
    A_s and dV_s/dX from the shaft's reference energy alone."""
    name, p4 = robot4
    q, x, _, _ = states(p4, 15)
    v = ref4.unpack4(p4)
    bare = massless_shaft(p4, i4=p4[12] + p4[13])
    jac = ref4.jacobian_fd4(p4, q)
    a_s = ref4.shaft_metric(v, x[:, :3])
    want_m = np.einsum("nki,nkl,nlj->nij", jac, a_s, jac)
    got_m = model4.mass_matrix(p4, q, x)[:, :3, :3] - model4.mass_matrix(bare, q, x)[:, :3, :3]
    assert rel(got_m, want_m) < 1e-7, name
    h = 1e-6 * p4[3]
    dv = np.stack([(ref4.shaft_potential(v, x[:, :3] + h * e) - ref4.shaft_potential(
        v, x[:, :3] - h * e)) / (2 * h) for e in np.eye(3)], axis=-1)
    got_g = model4.gravity(p4, q, x)[:, :3] - model4.gravity(bare, q, x)[:, :3]
    assert rel(got_g, np.einsum("nki,nk->ni", jac, dv)) < 1e-7, name


def _simulate(model4, p4, q0, qd0, torque, dt, steps):
    """RK4 of q-ddot = forward_dynamics(q, q-dot, torque(t)); returns t, q, q-dot."""
    def f(t, y):
        return np.concatenate([y[4:], model4.forward_dynamics(p4, y[:4], y[4:], torque(t))])
    y = np.concatenate([q0, qd0])
    out = [y]
    for k in range(steps):
        t = k * dt
        k1 = f(t, y)
        k2 = f(t + dt / 2, y + dt / 2 * k1)
        k3 = f(t + dt / 2, y + dt / 2 * k2)
        k4 = f(t + dt, y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(y)
    ys = np.array(out)
    return np.arange(steps + 1) * dt, ys[:, :4], ys[:, 4:]


@pytest.mark.parametrize("name,p4", [FOUR_AXIS_ROBOTS[0], FOUR_AXIS_ROBOTS[1],
                                     FOUR_AXIS_ROBOTS[7]], ids=lambda v: str(v)[:20])
def test_energy_balance_along_a_trajectory(model4, name, p4):
    """E(t) - E(0) = int q-dot^T tau dt under a time-varying torque (E = T + V, V from
    the reference), to the RK4 error: checked against 1e-6 of the work done."""
    q, _, qd, _ = states(p4, 1)
    g0 = model4.gravity(p4, q, model4.fk(p4, q))[0]
    amp = np.array([0.3, -0.2, 0.25, 0.05]) * (np.abs(g0).max() + p4[12] + p4[13])

    def torque(t):
        return g0 + amp * np.sin(np.array([3.0, 4.0, 5.0, 6.0]) * t)
    t, qs, qds = _simulate(model4, p4, q[0], 0.3 * qd[0], torque, 1e-4, 3000)
    mass = model4.mass_matrix(p4, qs, model4.fk(p4, qs))
    energy = 0.5 * np.einsum("ni,nij,nj->n", qds, mass, qds) + ref4.potential4(p4, qs)
    power = np.einsum("ni,ni->n", qds, np.array([torque(tt) for tt in t]))
    work = np.concatenate([[0.0], np.cumsum((power[1:] + power[:-1]) / 2 * np.diff(t))])
    scale = np.max(np.abs(work)) + np.max(np.abs(energy - energy[0]))
    assert np.all(np.isfinite(energy)), name
    assert np.max(np.abs(energy - energy[0] - work)) < 1e-6 * scale, name
