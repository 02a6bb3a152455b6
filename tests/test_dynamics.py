"""Dynamics of the NumPy kernels (Codourey's lumped model, eq. 24-34).

Checked against properties and independent constructions, never against
numbers taken from the generated code:

* M symmetric, and M ⪰ I_b·1 (M - I_b 1 = m_nt JᵀJ is positive semidefinite,
  eq. 27a), hence positive definite;
* coriolis_matrix · q̇ = coriolis;  Ṁ - 2C skew-symmetric (Ṁ by central
  differences along q(t) = q + t q̇, x = fk(q(t)));
* C = the Christoffel form of FD derivatives of M;
* M = the Hessian in q̇ of the reference kinetic energy (Codourey §4.4, J by
  FD of fk) — the energy M of (34) equals the virtual-work M of (27a);
* gravity = ∂V/∂q (FD of the reference potential, z from the reference
  Newton FK);
* inverse_dynamics = M q̈ + c + g;  forward_dynamics ∘ inverse_dynamics = id;
* free motion (τ = 0) conserves T + V; with a constant torque τ the energy
  balance is ΔE = ∫ q̇ᵀτ dt = τᵀΔq.

Finite-difference steps and their error budget as in test_kinematics_fd.py
(central differences with one Richardson step, truncation O(h⁴)).
"""

import numpy as np
import pytest

import reference as ref
from conftest import ROBOT_BY_NAME, sample_states

N = 120
SEED = 23
H_Q = 1e-3


def fro(a, axes=(-2, -1)):
    return np.sqrt(np.sum(np.asarray(a) ** 2, axis=axes))


def states(model, p, n=N, seed=SEED):
    return sample_states(model, p, n, seed)


def mass_along_fk(model, p):
    return lambda qq: model.mass_matrix(p, qq, model.fk(p, qq))


def test_mass_matrix_symmetric_and_bounded_below(model, robot):
    """Symmetric to rounding (1e-13 ‖M‖: entries are sums of a few products);
    every eigenvalue ≥ I_b (1 - 1e-12), which is stronger than definiteness."""
    name, p = robot
    q, x, _, _ = states(model, p)
    mass = model.mass_matrix(p, q, x)
    asym = fro(mass - np.swapaxes(mass, -1, -2)) / fro(mass)
    assert np.max(asym) < 1e-13, f"{name}: ‖M - Mᵀ‖/‖M‖ = {np.max(asym):.3e}"
    i_b = ref.lumped(p)[3]
    eig = np.linalg.eigvalsh(0.5 * (mass + np.swapaxes(mass, -1, -2)))
    assert np.min(eig) >= i_b * (1.0 - 1e-12), (
        f"{name}: smallest eigenvalue {np.min(eig):.6e} < I_b = {i_b:.6e}")


def test_coriolis_matrix_times_qdot_is_coriolis(model, robot):
    """Two kernels, one quantity: agreement to rounding, 1e-12 of ‖C‖‖q̇‖."""
    name, p = robot
    q, x, qd, _ = states(model, p)
    cmat = model.coriolis_matrix(p, q, x, qd)
    c = model.coriolis(p, q, x, qd)
    err = np.linalg.norm(np.einsum("...ij,...j->...i", cmat, qd) - c, axis=-1)
    scale = fro(cmat) * np.linalg.norm(qd, axis=-1)
    assert np.max(err / scale) < 1e-12, f"{name}: ‖C q̇ - c‖ / ‖C‖‖q̇‖ = {np.max(err / scale):.3e}"


def mdot_fd(model, p, q, qd):
    speed = np.linalg.norm(qd, axis=-1)
    unit = qd / speed[:, None]
    return ref.central_diff(mass_along_fk(model, p), q, unit, H_Q) * speed[:, None, None]


def test_mdot_minus_2c_is_skew(model, robot):
    """N = Ṁ - 2C: ‖N + Nᵀ‖ ≤ 1e-8 (‖Ṁ‖ + 2‖C‖).  The FD of M (a function of
    J, hence of the second derivatives of fk) is ~1e-11 accurate; a wrong
    Coriolis matrix (e.g. JᵀJ̇ transposed, or a factor 2) gives an O(1) ratio."""
    name, p = robot
    q, x, qd, _ = states(model, p)
    md = mdot_fd(model, p, q, qd)
    cmat = model.coriolis_matrix(p, q, x, qd)
    n = md - 2.0 * cmat
    ratio = fro(n + np.swapaxes(n, -1, -2)) / (fro(md) + 2.0 * fro(cmat))
    assert np.max(ratio) < 1e-8, f"{name}: ‖N + Nᵀ‖ / (‖Ṁ‖ + 2‖C‖) = {np.max(ratio):.3e}"


def christoffel_fd(model, p, q, qd):
    """C_ij = Σ_k Γ_ijk q̇_k, Γ_ijk = ½(∂M_ij/∂q_k + ∂M_ik/∂q_j - ∂M_jk/∂q_i),
    the derivatives by central differences with x following fk."""
    f = mass_along_fk(model, p)
    dm = np.stack([ref.central_diff(f, q, np.eye(3)[k], H_Q) for k in range(3)], axis=-1)
    # dm[..., i, j, k] = ∂M_ij/∂q_k;  swapaxes -> [i,j,k] = ∂M_ik/∂q_j;
    # moveaxis(-1 -> -3) -> [i,j,k] = dm[j,k,i] = ∂M_jk/∂q_i
    gamma = 0.5 * (dm + np.swapaxes(dm, -1, -2) - np.moveaxis(dm, -1, -3))
    return np.einsum("...ijk,...k->...ij", gamma, qd)


def test_coriolis_matrix_is_christoffel_form(model, robot):
    name, p = robot
    q, x, qd, _ = states(model, p)
    fd = christoffel_fd(model, p, q, qd)
    cmat = model.coriolis_matrix(p, q, x, qd)
    err = fro(cmat - fd) / fro(fd)
    assert np.max(err) < 1e-8, f"{name}: ‖C - C_Christoffel‖/‖C‖ = {np.max(err):.3e}"


def test_christoffel_helper_is_right():
    """The test's own Christoffel construction on a case known by hand:
    M = 1 + a aᵀ with a = ∇φ, φ = q2 sin q1 + q2 q3², i.e. T = ½|q̇|² + ½(φ̇)²,
    whose Christoffel matrix is C = a (H q̇)ᵀ, H the Hessian of φ."""
    def grad_phi(qq):
        q1, q2, q3 = qq[..., 0], qq[..., 1], qq[..., 2]
        return np.stack([q2 * np.cos(q1), np.sin(q1) + q3 ** 2, 2 * q2 * q3], -1)

    class Fake:
        @staticmethod
        def mass_matrix(p, qq, xx):
            a = grad_phi(qq)
            return np.eye(3) + a[..., :, None] * a[..., None, :]

        @staticmethod
        def fk(p, qq):
            return qq

    q1, q2, q3 = 0.3, -0.4, 0.7
    q = np.array([[q1, q2, q3]])
    qd = np.array([[1.1, 0.5, -2.0]])
    hess = np.array([[-q2 * np.sin(q1), np.cos(q1), 0.0],
                     [np.cos(q1), 0.0, 2 * q3],
                     [0.0, 2 * q3, 2 * q2]])
    want = np.outer(grad_phi(q[0]), hess @ qd[0])
    got = christoffel_fd(Fake, None, q, qd)[0]
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-10)


def test_mass_matrix_is_hessian_of_kinetic_energy(model, robot):
    """Codourey §4.4: T = ½ I_b|q̇|² + ½ m_nt|J q̇|² with J by FD of fk; its Hessian
    in q̇ (T is exactly quadratic, so the second differences with unit steps are
    exact up to rounding) equals the kernel M of (27a).  Error budget: the FD J
    (~1e-11 relative, see test_kinematics_fd.py), doubled; asserted 1e-8."""
    name, p = robot
    q, x, _, _ = states(model, p)
    jac = ref.jacobian_fd(lambda qq: model.fk(p, qq), q, H_Q)
    hess = ref.quadratic_form_matrix(lambda u: ref.kinetic_energy(p, u, jac), q.shape[:-1], 3)
    mass = model.mass_matrix(p, q, x)
    err = fro(mass - hess) / fro(hess)
    assert np.max(err) < 1e-8, f"{name}: ‖M - ∂²T/∂q̇²‖/‖M‖ = {np.max(err):.3e}"


def test_gravity_is_gradient_of_potential(model, robot):
    """g = ∂V/∂q, V = m_nt g z(q) - m_b r_Gb g Σ sin q_i, z from the reference
    Newton FK (converged to ~1e-16, so the FD rounding is ~ε|V|/h ≈ 1e-12 of
    the natural scale m_nt g l_a); asserted 1e-8 of ‖g‖ floored at m_b r_Gb g."""
    name, p = robot
    q, x, _, _ = states(model, p)

    def pot(qq):
        return ref.potential_energy(p, qq, ref.fk_newton(p, qq)[..., 2])

    grad = np.stack([ref.central_diff(pot, q, np.eye(3)[k], H_Q) for k in range(3)], -1)
    grav = model.gravity(p, q, x)
    v = ref.unpack(p)
    _, m_b, r_gb, _ = ref.lumped(p)
    floor = m_b * r_gb * v["g"]
    err = np.linalg.norm(grav - grad, axis=-1) / np.maximum(np.linalg.norm(grad, axis=-1), floor)
    assert np.max(err) < 1e-8, f"{name}: ‖g - ∂V/∂q‖/‖g‖ = {np.max(err):.3e}"


def test_inverse_dynamics_is_m_qdd_plus_c_plus_g(model, robot):
    """τ = M q̈ + c + g with x = fk(q): same terms, rounding only; 1e-12 of the
    sum of the magnitudes of the three terms."""
    name, p = robot
    q, x, qd, qdd = states(model, p)
    tau = model.inverse_dynamics(p, q, qd, qdd)
    terms = (np.einsum("...ij,...j->...i", model.mass_matrix(p, q, x), qdd),
             model.coriolis(p, q, x, qd), model.gravity(p, q, x))
    scale = sum(np.linalg.norm(t, axis=-1) for t in terms)
    err = np.linalg.norm(tau - sum(terms), axis=-1) / scale
    assert np.max(err) < 1e-12, f"{name}: ‖τ - (Mq̈ + c + g)‖ / scale = {np.max(err):.3e}"


def test_forward_dynamics_inverts_inverse_dynamics(model, robot):
    """q̈ = M⁻¹(τ - c - g): rounding amplified by cond(M) ≤ (I_b + m_nt‖J‖²)/I_b
    (≤ ~1e3 at the margin, so ≤ ~2e-13; measured 4e-15) → 1e-12 relative."""
    name, p = robot
    q, _, qd, qdd = states(model, p)
    tau = model.inverse_dynamics(p, q, qd, qdd)
    back = model.forward_dynamics(p, q, qd, tau)
    err = np.linalg.norm(back - qdd, axis=-1) / np.linalg.norm(qdd, axis=-1)
    assert np.max(err) < 1e-12, f"{name}: ‖FD(ID(q̈)) - q̈‖/‖q̈‖ = {np.max(err):.3e}"
    tau2 = model.inverse_dynamics(p, q, qd, model.forward_dynamics(p, q, qd, qdd * 0.7))
    err2 = np.linalg.norm(tau2 - 0.7 * qdd, axis=-1) / np.linalg.norm(0.7 * qdd, axis=-1)
    assert np.max(err2) < 1e-10, f"{name}: ‖ID(FD(τ)) - τ‖/‖τ‖ = {np.max(err2):.3e}"


# ------------------------------------------------------------------ energy
ENERGY_ROBOTS = ["autonox_rl5", "clavel", "random1"]
#: Relative energy error allowed per robot: the RK4 error of each run with a margin.
#: Measured drift: RL5 2.6e-13, random1 8e-14 (slow, RK4 error at round-off);
#: Clavel 2.7e-8 (2 rad in 0.3 s, the dt^4 error of the integrator).
ENERGY_TOL = {"autonox_rl5": 1e-10, "clavel": 1e-6, "random1": 1e-10}
T_END = 0.3        # s
DT = 5e-4          # s, fixed RK4 step
N_TRAJ = 6


def energy(model, p, q, qd):
    x = model.fk(p, q)
    mass = model.mass_matrix(p, q, x)
    t = 0.5 * np.einsum("...i,...ij,...j->...", qd, mass, qd)
    return t, ref.potential_energy(p, q, x[..., 2])


def rk4(model, p, q, qd, tau, t_end=T_END, dt=DT):
    """Fixed-step classical RK4 of q̈ = forward_dynamics(q, q̇, τ), a batch of
    trajectories at once; returns the trajectory (steps+1, n, 3) of q and q̇."""
    def f(q_, qd_):
        return qd_, model.forward_dynamics(p, q_, qd_, tau)

    qs, qds = [q], [qd]
    for _ in range(int(round(t_end / dt))):
        k1q, k1v = f(q, qd)
        k2q, k2v = f(q + 0.5 * dt * k1q, qd + 0.5 * dt * k1v)
        k3q, k3v = f(q + 0.5 * dt * k2q, qd + 0.5 * dt * k2v)
        k4q, k4v = f(q + dt * k3q, qd + dt * k3v)
        q = q + dt / 6.0 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qd = qd + dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v)
        qs.append(q)
        qds.append(qd)
    return np.array(qs), np.array(qds)


def start_states(model, p):
    """Sampled states with gentle velocities (q̇/3, ≤ 1 rad/s) so that 0.3 s of
    free fall stays inside the workspace; starting near the middle of Q_RANGE."""
    q, _, qd, _ = sample_states(model, p, 400, SEED + 7)
    pick = np.argsort(np.max(np.abs(q - 0.35), axis=-1))[:N_TRAJ]
    return np.array(q[pick]), np.array(qd[pick]) / 3.0


@pytest.mark.parametrize("name", ENERGY_ROBOTS)
def test_free_motion_conserves_energy(model, name):
    """τ = 0: E = ½q̇ᵀMq̇ + V is constant up to the integrator's error.
    Classical RK4 with dt = 0.5 ms: its energy error scales as dt⁴ (halving dt
    divides the drift by ~16 on these robots, so it is in its asymptotic range)
    and stays below 3e-8 of the energy exchanged on the fastest of them (the
    light Clavel Delta, 2 rad of travel in 0.3 s).  Asserted:
    |E(t) - E(0)| ≤ ENERGY_TOL · max_t (T + |V - V(0)|), per robot 30x (Clavel)
    to 400x (the slow robots, whose RK4 error is at round-off) above the
    measured drift.  The test is sensitive: q̈ computed with 0.999 c drifts by
    5e-5 .. 1.6e-3, with 1.0001 g by 5e-5, of that scale (measured by
    perturbing the kernels)."""
    p = ROBOT_BY_NAME[name]
    q0, qd0 = start_states(model, p)
    qs, qds = rk4(model, p, q0, qd0, np.zeros_like(q0))
    assert np.all(np.isfinite(qs)) and np.all(np.isfinite(qds)), f"{name}: left the workspace"
    t, v = energy(model, p, qs, qds)
    e = t + v
    scale = np.max(t + np.abs(v - v[0]), axis=0)
    drift = np.max(np.abs(e - e[0]), axis=0) / scale
    travel = np.max(np.abs(qs[-1] - qs[0]))
    print(f"{name}: max relative energy drift {np.max(drift):.2e}, max joint travel {travel:.2f} rad")
    assert travel > 0.05, "the trajectories hardly move: the test would prove nothing"
    assert np.max(drift) < ENERGY_TOL[name], f"{name}: relative drift of T + V {np.max(drift):.3e}"


@pytest.mark.parametrize("name", ENERGY_ROBOTS)
def test_energy_balance_with_torque(model, name):
    """Constant τ ≠ 0: E(t) - E(0) = ∫ q̇ᵀτ dt = τᵀ(q(t) - q(0)), same RK4 budget.
    τ = 0.6 g(q0) + a seeded torque of the same size, so that the work done is
    a sizeable part of the energy exchanged."""
    p = ROBOT_BY_NAME[name]
    q0, qd0 = start_states(model, p)
    rng = np.random.default_rng(99)
    g0 = model.gravity(p, q0, model.fk(p, q0))
    tau = 0.6 * g0 + rng.uniform(-0.4, 0.4, size=q0.shape) * np.abs(g0).max()
    qs, qds = rk4(model, p, q0, qd0, tau, t_end=0.2)
    assert np.all(np.isfinite(qs)) and np.all(np.isfinite(qds)), f"{name}: left the workspace"
    t, v = energy(model, p, qs, qds)
    work = np.einsum("...i,...i->...", qs - qs[0], tau)
    scale = np.max(t + np.abs(v - v[0]) + np.abs(work), axis=0)
    imbalance = np.max(np.abs((t + v) - (t[0] + v[0]) - work), axis=0) / scale
    assert np.max(np.abs(work[-1]) / scale) > 0.05, "torque does little work: test too weak"
    print(f"{name}: energy imbalance {np.max(imbalance):.2e}")
    assert np.max(imbalance) < ENERGY_TOL[name], f"{name}: |ΔE - τᵀΔq| / scale {np.max(imbalance):.2e}"
