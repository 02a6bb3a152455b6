"""Forearm axial forces (kernel ``forearm_force`` of both models), tension positive.

Two independent references:

* statics by hand: at rest the forearm forces hold the plate, sum_i f_i (C_i -
  B_i)/l_b = m_eff g z-hat, with m_eff = m_nt (lumped; Codourey eq. 16) or
  m_p + 3 m_f / 2 (rod: half of each forearm hangs on the plate).  In the
  symmetric pose this is f = m_eff g l_b / (3 (C_z - z)), one line of algebra;
  in any pose a 3x3 solve with the reference s_i;
* the constrained equations in all six coordinates y = (q, X), solved as one
  saddle-point system (thesis eq. 2.4 with eq. 2.5, not reduced):
      [A  -Phi_y^T] [y-ddot]   [Q - b - dV/dy      ]
      [Phi_y    0 ] [lambda] = [-(d/dt Phi_y) y-dot],   Q = (tau, 0),
  with A, b and dV/dy from NumPy energies of the bodies (the rod's from
  test_rod.py) by polarisation and finite differences, and tau from the
  model's inverse dynamics.  Its q-ddot must be the one tau was made for and
  its lambda the kernel's, f = -2 l_b lambda.
"""

from __future__ import annotations

import numpy as np
import pytest

import reference as ref
from conftest import ROBOT_BY_NAME, ROBOTS, sample_states
from test_rod import rod_base

N = 40
SEED = 77
H = 1e-4




def plate_load(kind, p):
    """Mass the forearms carry at rest: m_nt (lumped) or m_p + 3 m_f / 2 (rod)."""
    if kind == "lumped":
        return ref.lumped(p)[0]
    _, m_p, m_f, _ = rod_base(p)
    return m_p + 1.5 * m_f


@pytest.mark.parametrize("q0", [0.1, 0.5, 0.9])
def test_symmetric_static_forces_by_hand(both_models, robot, q0):
    """f_i = m_eff g l_b / (3 (C_z - z)) on every arm, z from the reference FK."""
    kind, mod = both_models.kind, both_models.module
    name, p = robot
    v = ref.unpack(p)
    q = np.full(3, q0)
    x = ref.fk_newton(p, q)
    assert np.allclose(x[:2], 0.0, atol=1e-12)
    drop = -v["l_a"] * np.sin(q0) - x[2]
    want = plate_load(kind, p) * v["g"] * v["l_b"] / (3.0 * drop)
    got = mod.forearm_force(p, q, np.zeros(3), np.zeros(3))
    assert want > 0, "a hanging plate pulls its forearms"
    np.testing.assert_allclose(got, want, rtol=1e-12, err_msg=f"{kind} {name}")


def test_static_forces_in_any_pose(both_models, robot):
    """At rest sum_i f_i (C_i - B_i) / l_b = m_eff g z-hat: a 3x3 solve per state
    (rounding only: measured 9e-16, asserted 1e-12)."""
    kind, mod = both_models.kind, both_models.module
    name, p = robot
    v = ref.unpack(p)
    q, x, _, _ = sample_states(mod, p, N, SEED)
    s = ref.s_vectors(p, q, x)                                   # B_i - C_i
    rhs = np.broadcast_to([0.0, 0.0, plate_load(kind, p) * v["g"]], x.shape)
    want = np.linalg.solve(np.swapaxes(-s / v["l_b"], -1, -2), rhs[..., None])[..., 0]
    got = mod.forearm_force(p, q, np.zeros_like(q), np.zeros_like(q))
    err = np.max(np.abs(got - want), axis=-1) / np.max(np.abs(want), axis=-1)
    assert np.max(err) < 1e-12, f"{kind} {name}: static forces off by {np.max(err):.2e}"


# ------------------------------------------------------------------ the constrained equations
def kinetic6(kind, p, q, qd, xd):
    """T(q, q-dot, X-dot) of all bodies in the six coordinates (no closure used)."""
    qd, xd = np.asarray(qd, dtype=float), np.asarray(xd, dtype=float)
    if kind == "lumped":
        m_nt, _, _, i_b = ref.lumped(p)
        return 0.5 * i_b * np.sum(qd ** 2, axis=-1) + 0.5 * m_nt * np.sum(xd ** 2, axis=-1)
    i_a, m_p, m_f, _ = rod_base(p)
    v_c = -ref.b_vectors(p, q) * qd[..., None]
    v_b = xd[..., None, :]
    rods = m_f / 6.0 * np.sum(v_c * v_c + v_c * v_b + v_b * v_b, axis=(-2, -1))
    return 0.5 * i_a * np.sum(qd ** 2, axis=-1) + rods + 0.5 * m_p * np.sum(xd ** 2, axis=-1)


def potential6(kind, p, y):
    """V(q, X) of all bodies."""
    q, x = y[..., :3], y[..., 3:]
    g = ref.unpack(p)["g"]
    if kind == "lumped":
        return ref.potential_energy(p, q, x[..., 2])
    _, m_p, m_f, mr_a = rod_base(p)
    c_z = ref.elbows(p, q)[..., 2]
    return g * (-mr_a * np.sum(np.sin(q), axis=-1)
                + m_f * np.sum(c_z + x[..., 2:3], axis=-1) / 2.0 + m_p * x[..., 2])


def metric6(kind, p, y):
    """A(y) (..., 6, 6) by polarisation of the exactly quadratic T."""
    return ref.quadratic_form_matrix(
        lambda u: kinetic6(kind, p, y[..., :3], u[..., :3], u[..., 3:]), y.shape[:-1], 6)


def constraint_jacobian(p, y):
    """Phi_y (..., 3, 6): dPhi_i/dq_i = 2 s_i . b_i, dPhi_i/dX = 2 s_i^T."""
    q, x = y[..., :3], y[..., 3:]
    s = ref.s_vectors(p, q, x)
    phi_q = 2.0 * np.sum(s * ref.b_vectors(p, q), axis=-1)
    out = np.zeros(y.shape[:-1] + (3, 6))
    for i in range(3):
        out[..., i, i] = phi_q[..., i]
    out[..., :, 3:] = 2.0 * s
    return out


def saddle_point_solution(kind, p, q, x, qd, tau):
    """(q-ddot, lambda) of the unreduced constrained equations at (q, x, q-dot, tau)."""
    y = np.concatenate([q, x], axis=-1)
    jac = ref.jacobian_fd(lambda qq: ref.fk_newton(p, qq), q, 1e-3)
    yd = np.concatenate([qd, np.einsum("nij,nj->ni", jac, qd)], axis=-1)
    a = metric6(kind, p, y)
    da = np.stack([ref.central_diff(lambda yy: metric6(kind, p, yy), y, np.eye(6)[c], H)
                   for c in range(6)], axis=1)                       # (n, c, 6, 6)
    adot_yd = np.einsum("ncab,nc,nb->na", da, yd, yd)
    quad = np.einsum("nabc,nb,nc->na", da, yd, yd)                   # d/dy_a (yd^T A yd)
    b = adot_yd - 0.5 * quad
    grad_v = np.stack([ref.central_diff(lambda yy: potential6(kind, p, yy), y, np.eye(6)[c], H)
                       for c in range(6)], axis=-1)
    phi_y = constraint_jacobian(p, y)
    gamma = -np.einsum("nij,nj->ni", ref.central_diff(
        lambda yy: constraint_jacobian(p, yy), y, yd, H), yd)
    n = len(q)
    kkt = np.zeros((n, 9, 9))
    kkt[:, :6, :6] = a
    kkt[:, :6, 6:] = -np.swapaxes(phi_y, -1, -2)
    kkt[:, 6:, :6] = phi_y
    force = np.concatenate([tau, np.zeros((n, 3))], axis=-1) - b - grad_v
    sol = np.linalg.solve(kkt, np.concatenate([force, gamma], axis=-1)[..., None])[..., 0]
    return sol[:, :3], sol[:, 6:]


@pytest.mark.parametrize("name", ["autonox_rl5", "irb360_like", "clavel", "random2", "random4"])
def test_forces_are_multipliers_of_the_constrained_equations(both_models, name):
    """The saddle-point system returns the q-ddot tau was computed for and the
    kernel's lambda.  Budget: FD of A and Phi_y (step 1e-4 with a Richardson
    step, ~1e-10) and of V; J by FD of the Newton FK (~1e-11); cond of the
    9x9 system ~1e4.  Measured <= 1.2e-11 over both models; asserted 1e-9 of the
    largest force / q-ddot."""
    kind, mod = both_models.kind, both_models.module
    p = ROBOT_BY_NAME[name]
    q, x, qd, qdd = sample_states(mod, p, N, SEED + 1)
    tau = mod.inverse_dynamics(p, q, qd, qdd)
    qdd_kkt, lam = saddle_point_solution(kind, p, q, x, qd, tau)
    f = mod.forearm_force(p, q, qd, qdd)
    f_kkt = -2.0 * ref.unpack(p)["l_b"] * lam
    err_a = np.max(np.abs(qdd_kkt - qdd), axis=-1) / np.max(np.abs(qdd), axis=-1)
    err_f = np.max(np.abs(f_kkt - f), axis=-1) / np.max(np.abs(f), axis=-1)
    print(f"{kind} {name}: q-ddot {np.max(err_a):.1e}, forces {np.max(err_f):.1e}")
    assert np.max(err_a) < 1e-9, f"{kind} {name}: saddle-point q-ddot off by {np.max(err_a):.2e}"
    assert np.max(err_f) < 1e-9, f"{kind} {name}: forces off by {np.max(err_f):.2e}"


def test_fast_motion_can_push_a_forearm(model):
    """Dynamics change the sign: the RL5 hanging at rest pulls every forearm, but a
    hard upward acceleration of one arm (q-ddot_1 = -300 rad/s^2) compresses at
    least one of them; the kernel must show both, so a user can find the cycles
    that unload the spring-held joints."""
    p = ROBOT_BY_NAME["autonox_rl5"]
    q = np.full(3, 0.4)
    assert np.all(model.forearm_force(p, q, np.zeros(3), np.zeros(3)) > 0)
    f = model.forearm_force(p, q, np.zeros(3), np.array([-300.0, 0.0, 0.0]))
    assert np.min(f) < 0, f"forces {f}"


def test_forces_nan_where_fk_fails(both_models):
    """No assembly: NaN forces and status UNREACHABLE, as every dynamics kernel."""
    mod = both_models.module
    p = ROBOTS[0][1]
    q = np.array([0.0, np.pi, 0.0])
    f, status = mod.forearm_force_with_status(p, q, np.zeros(3), np.zeros(3))
    assert np.all(np.isnan(f)) and int(status) == mod.UNREACHABLE


@pytest.mark.parametrize("kernel", ["forearm_force", "regressor"])
def test_c_kernels_match_numpy(both_models, c_library, kernel):
    """forearm_force and regressor of the C library, per state and in batch,
    against NumPy (1e-12 of the output's size); the batch writes every element."""
    import ctypes

    from conftest import DeltaParams
    prefix, mod = both_models.prefix, both_models.module
    p = ROBOT_BY_NAME["random3"]
    q, _, qd, qdd = sample_states(mod, p, 6, SEED + 5)
    want = getattr(mod, kernel)(p, q, qd, qdd).reshape(len(q), -1)
    dbl = ctypes.POINTER(ctypes.c_double)
    single = getattr(c_library, f"{prefix}_{kernel}")
    single.argtypes = [ctypes.POINTER(DeltaParams), dbl, dbl, dbl, dbl]
    batch = getattr(c_library, f"{prefix}_{kernel}_batch")
    batch.argtypes = [ctypes.POINTER(DeltaParams), ctypes.c_size_t, dbl, dbl, dbl, dbl]
    params = DeltaParams(*p)
    ins = [np.ascontiguousarray(a) for a in (q, qd, qdd)]
    out = np.full_like(want, 12345.0)
    assert batch(ctypes.byref(params), len(q), *[a.ctypes.data_as(dbl) for a in ins],
                 out.ctypes.data_as(dbl)) == 0
    tol = 1e-12 * np.max(np.abs(want))
    np.testing.assert_allclose(out, want, rtol=0, atol=tol)
    for k in range(len(q)):
        one = np.full(want.shape[1], 12345.0)
        assert single(ctypes.byref(params), *[a[k].ctypes.data_as(dbl) for a in ins],
                      one.ctypes.data_as(dbl)) == 0
        np.testing.assert_allclose(one, want[k], rtol=0, atol=tol)
