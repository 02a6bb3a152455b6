"""The forearms-as-rods model, generated/python/delta_rod_model.py and generated/c.

Checked against an independent NumPy formulation of the rod energies
(``rod_kinetic``, ``rod_potential`` below: written from the thesis's bodies,
with the reference Newton FK and finite-difference Jacobians, nothing from the
generator) and against the properties Lagrange's equations guarantee:

* M symmetric, M >= I_a 1 (M - I_a 1 = G^T A' G with A' the PSD metric of
  forearms and plate), M = d^2 T / d q-dot^2 of the reference energy;
* g = dV/dq of the reference potential;
* C q-dot = c, C = the Christoffel form of finite differences of M, and
  M-dot - 2C skew-symmetric;
* tau = M q-ddot + c + g, forward dynamics inverts inverse dynamics;
* free motion conserves T + V; under a time-varying torque dE/dt = q-dot^T tau;
* the C library gives the NumPy results.
"""

from __future__ import annotations

import numpy as np
import pytest

import reference as ref
from conftest import ROBOT_BY_NAME, ROOT, _wrap, sample_states

N = 120
SEED = 31
H_Q = 1e-3


# ------------------------------------------------------------------ independent rod energies
def rod_base(p):
    """(I_a, m_p, m_f, m_a r_a) from the conventions' parameters."""
    v = ref.unpack(p)
    i_a = v["i_motor"] + v["l_a"] ** 2 * (v["m_arm"] / 3.0 + v["m_elbow"])
    return (i_a, v["m_plate"] + v["m_payload"], v["m_forearm"],
            v["l_a"] * (v["m_arm"] / 2.0 + v["m_elbow"]))


def rod_kinetic(p, q, qd, jac):
    """T = 1/2 I_a |q-dot|^2 + sum_i m_f/6 (|v_C|^2 + v_C.v_B + |v_B|^2) + 1/2 m_p |v_B|^2,
    v_C,i = (dC_i/dq_i) q-dot_i = -b_i q-dot_i, v_B = X-dot = J q-dot."""
    i_a, m_p, m_f, _ = rod_base(p)
    qd = np.asarray(qd, dtype=float)
    v_c = -ref.b_vectors(p, q) * qd[..., None]
    v_b = np.einsum("...ij,...j->...i", jac, qd)[..., None, :]
    forearms = m_f / 6.0 * np.sum(np.sum(v_c * v_c + v_c * v_b + v_b * v_b, axis=-1), axis=-1)
    return 0.5 * i_a * np.sum(qd * qd, axis=-1) + forearms + 0.5 * m_p * np.sum(
        v_b[..., 0, :] ** 2, axis=-1)


def rod_potential(p, q, x):
    """V = -g m_a r_a sum sin q_i + sum_i m_f g (C_i,z + z)/2 + m_p g z."""
    v = ref.unpack(p)
    _, m_p, m_f, mr_a = rod_base(p)
    z = np.asarray(x)[..., 2]
    c_z = ref.elbows(p, q)[..., 2]
    return v["g"] * (-mr_a * np.sum(np.sin(q), axis=-1)
                     + m_f * np.sum(c_z + z[..., None], axis=-1) / 2.0 + m_p * z)


def fro(a):
    return np.sqrt(np.sum(np.asarray(a) ** 2, axis=(-2, -1)))


def states(model, p, n=N, seed=SEED):
    return sample_states(model, p, n, seed)


# ------------------------------------------------------------------ properties
def test_mass_matrix_symmetric_and_bounded_below(rod_model, robot):
    name, p = robot
    q, x, _, _ = states(rod_model, p)
    mass = rod_model.mass_matrix(p, q, x)
    assert np.max(fro(mass - np.swapaxes(mass, -1, -2)) / fro(mass)) < 1e-14
    eig = np.linalg.eigvalsh(mass)
    i_a = rod_base(p)[0]
    assert np.min(eig) >= i_a * (1.0 - 1e-12), f"{name}: eigenvalue {np.min(eig):.6e} < I_a"


def test_mass_matrix_is_hessian_of_rod_kinetic_energy(rod_model, robot):
    """T is exactly quadratic in q-dot, so polarisation gives its Hessian; J by
    central differences of the reference Newton FK (~1e-11); asserted 1e-8."""
    name, p = robot
    q, x, _, _ = states(rod_model, p)
    jac = ref.jacobian_fd(lambda qq: ref.fk_newton(p, qq), q, H_Q)
    hess = ref.quadratic_form_matrix(lambda u: rod_kinetic(p, q, u, jac), q.shape[:-1], 3)
    err = fro(rod_model.mass_matrix(p, q, x) - hess) / fro(hess)
    assert np.max(err) < 1e-8, f"{name}: |M - d2T/dqd2| / |M| = {np.max(err):.3e}"


def test_gravity_is_gradient_of_rod_potential(rod_model, robot):
    """g = dV/dq with V of the reference along the reference FK; 1e-8 of |g|
    floored at g (m_a r_a + m_f l_a / 2)."""
    name, p = robot
    q, x, _, _ = states(rod_model, p)

    def pot(qq):
        return rod_potential(p, qq, ref.fk_newton(p, qq))

    grad = np.stack([ref.central_diff(pot, q, np.eye(3)[k], H_Q) for k in range(3)], -1)
    v = ref.unpack(p)
    floor = v["g"] * (rod_base(p)[3] + v["m_forearm"] * v["l_a"] / 2.0)
    err = np.linalg.norm(rod_model.gravity(p, q, x) - grad, axis=-1) / np.maximum(
        np.linalg.norm(grad, axis=-1), floor)
    assert np.max(err) < 1e-8, f"{name}: |g - dV/dq| / |g| = {np.max(err):.3e}"


def mass_derivatives(model, p, q):
    """dM/dq_k, k = 0..2, by central differences along the FK: (3, n, 3, 3)."""
    def mass(qq):
        return model.mass_matrix(p, qq, model.fk(p, qq))
    return np.stack([ref.central_diff(mass, q, np.eye(3)[k], H_Q) for k in range(3)])


def test_coriolis_matrix_is_christoffel_form(rod_model, robot):
    """C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) q-dot_k; C q-dot = c;
    N = M-dot - 2C skew.  FD of M: ~1e-11 relative; asserted 1e-8."""
    name, p = robot
    q, x, qd, _ = states(rod_model, p)
    dm = mass_derivatives(rod_model, p, q)
    mdot = np.einsum("knij,nk->nij", dm, qd)
    t2 = np.einsum("jnik,nk->nij", dm, qd)
    t3 = np.einsum("injk,nk->nij", dm, qd)
    want = 0.5 * (mdot + t2 - t3)
    cmat = rod_model.coriolis_matrix(p, q, x, qd)
    err = fro(cmat - want) / fro(want)
    assert np.max(err) < 1e-8, f"{name}: |C - C_Christoffel| / |C| = {np.max(err):.3e}"
    c = rod_model.coriolis(p, q, x, qd)
    lin = np.linalg.norm(np.einsum("nij,nj->ni", cmat, qd) - c, axis=-1)
    assert np.max(lin / (fro(cmat) * np.linalg.norm(qd, axis=-1))) < 1e-12
    skew = mdot - 2 * cmat
    sym = fro(skew + np.swapaxes(skew, -1, -2)) / (fro(mdot) + 2 * fro(cmat))
    assert np.max(sym) < 1e-8, f"{name}: |N + N^T| / scale = {np.max(sym):.3e}"


def test_inverse_and_forward_dynamics(rod_model, robot):
    """tau = M q-ddot + c + g (rounding, 1e-12); FD(ID(q-ddot)) = q-ddot (cond(M) ~1e3, 1e-10)."""
    name, p = robot
    q, x, qd, qdd = states(rod_model, p)
    tau = rod_model.inverse_dynamics(p, q, qd, qdd)
    terms = (np.einsum("nij,nj->ni", rod_model.mass_matrix(p, q, x), qdd),
             rod_model.coriolis(p, q, x, qd), rod_model.gravity(p, q, x))
    scale = sum(np.linalg.norm(t, axis=-1) for t in terms)
    assert np.max(np.linalg.norm(tau - sum(terms), axis=-1) / scale) < 1e-12
    back = rod_model.forward_dynamics(p, q, qd, tau)
    err = np.linalg.norm(back - qdd, axis=-1) / np.linalg.norm(qdd, axis=-1)
    assert np.max(err) < 1e-10, f"{name}: |FD(ID(qdd)) - qdd| / |qdd| = {np.max(err):.3e}"


def test_rod_and_lumped_models_differ(rod_model, model):
    """The two models are different models (if the rod module were a copy of the
    lumped one, every test above would still pass for the wrong model): on the
    RL5 their mass matrices differ by 0.3 % to 4 % of their size, far above the
    1e-15 of rounding; asserted > 1e-4 in every state."""
    p = ROBOT_BY_NAME["autonox_rl5"]
    q, x, _, _ = states(rod_model, p)
    diff = fro(rod_model.mass_matrix(p, q, x) - model.mass_matrix(p, q, x))
    assert np.min(diff / fro(model.mass_matrix(p, q, x))) > 1e-4


# ------------------------------------------------------------------ energy balance
ENERGY_ROBOTS = ["autonox_rl5", "clavel", "random1"]
T_END, DT, N_TRAJ = 0.2, 5e-4, 6


def rk4_with_work(model, p, q, qd, torque, t_end=T_END, dt=DT):
    """Classical RK4 of (q, q-dot, W) with q-ddot = forward_dynamics(q, q-dot, tau(t))
    and W-dot = q-dot^T tau(t): W(t) is the work of the motors, to RK4 accuracy."""
    def f(t, q_, qd_):
        tau = torque(t)
        return qd_, model.forward_dynamics(p, q_, qd_, tau), np.sum(qd_ * tau, axis=-1)

    w = np.zeros(len(q))
    out = [(q, qd, w)]
    for k in range(int(round(t_end / dt))):
        t = k * dt
        k1 = f(t, q, qd)
        k2 = f(t + dt / 2, q + dt / 2 * k1[0], qd + dt / 2 * k1[1])
        k3 = f(t + dt / 2, q + dt / 2 * k2[0], qd + dt / 2 * k2[1])
        k4 = f(t + dt, q + dt * k3[0], qd + dt * k3[1])
        q, qd, w = (v + dt / 6 * (a + 2 * b + 2 * c + d)
                    for v, a, b, c, d in zip((q, qd, w), k1, k2, k3, k4))
        out.append((q, qd, w))
    return [np.array(v) for v in zip(*out)]


def rod_energy(model, p, q, qd):
    x = model.fk(p, q)
    t = 0.5 * np.einsum("...i,...ij,...j->...", qd, model.mass_matrix(p, q, x), qd)
    return t, rod_potential(p, q, x)


def start_states(model, p):
    q, _, qd, _ = sample_states(model, p, 400, SEED + 7)
    pick = np.argsort(np.max(np.abs(q - 0.35), axis=-1))[:N_TRAJ]
    return np.array(q[pick]), np.array(qd[pick]) / 3.0


@pytest.mark.parametrize("name", ENERGY_ROBOTS)
@pytest.mark.parametrize("driven", [False, True], ids=["free", "driven"])
def test_energy_balance(rod_model, name, driven):
    """E(t) - E(0) = W(t) (W = 0 in free motion), E = 1/2 q-dot^T M q-dot + V_reference.
    RK4 with dt = 0.5 ms: its error is O(dt^4), ~1e-8 of the energy exchanged
    measured <= 3e-11 of the energy exchanged (Clavel), <= 1e-13 on the others;
    asserted 1e-8 on Clavel, 1e-11 on the others (a wrong term of c or g gives 1e-2 .. 1).
    Driven: tau(t) = 0.6 g(q0) (1 + 0.5 sin 20 t) + a seeded torque of the same
    size, so the work is a sizeable part of the exchange."""
    p = ROBOT_BY_NAME[name]
    q0, qd0 = start_states(rod_model, p)
    g0 = rod_model.gravity(p, q0, rod_model.fk(p, q0))
    rng = np.random.default_rng(5)
    extra = rng.uniform(-0.4, 0.4, size=q0.shape) * np.abs(g0).max()

    def torque(t):
        return (0.6 * g0 * (1 + 0.5 * np.sin(20 * t)) + extra) if driven else 0 * g0

    qs, qds, work = rk4_with_work(rod_model, p, q0, qd0, torque)
    assert np.all(np.isfinite(qs)), f"{name}: left the workspace"
    t, v = rod_energy(rod_model, p, qs, qds)
    scale = np.max(t + np.abs(v - v[0]) + np.abs(work), axis=0)
    imbalance = np.max(np.abs(t + v - t[0] - v[0] - work), axis=0) / scale
    assert np.max(np.abs(qs[-1] - qs[0])) > 0.05, "the trajectories hardly move"
    if driven:
        assert np.min(np.abs(work[-1]) / scale) > 0.02, "torque does little work"
    print(f"{name} {'driven' if driven else 'free'}: imbalance {np.max(imbalance):.2e}")
    tol = 1e-8 if name == "clavel" else 1e-11    # >= 100x the measured imbalance
    assert np.max(imbalance) < tol, f"{name}: |dE - W| / scale = {np.max(imbalance):.3e}"


# ------------------------------------------------------------------ C library
@pytest.mark.parametrize("kernel", ["fk", "mass_matrix", "coriolis", "coriolis_matrix",
                                    "gravity", "inverse_dynamics", "forward_dynamics"])
def test_c_library_matches_numpy(rod_model, c_library, kernel):
    """delta_rod_* of the compiled C library against the NumPy module, 1e-12 relative."""
    fn = _wrap(c_library, "delta_rod_", kernel)
    for name in ("autonox_rl5", "random3"):
        p = ROBOT_BY_NAME[name]
        q, x, qd, qdd = states(rod_model, p, n=10)
        for k in range(10):
            args = {"fk": (q[k],), "mass_matrix": (q[k], x[k]), "gravity": (q[k], x[k]),
                    "coriolis": (q[k], x[k], qd[k]), "coriolis_matrix": (q[k], x[k], qd[k]),
                    "inverse_dynamics": (q[k], qd[k], qdd[k]),
                    "forward_dynamics": (q[k], qd[k], qdd[k])}[kernel]
            out, status = fn(p, *args)
            want = getattr(rod_model, kernel)(p, *args)
            assert status == 0
            np.testing.assert_allclose(out, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())


# ------------------------------------------------------------------ documented table
def test_documented_lumping_table_is_current():
    """The lumping-error table of docs/lumping.md is what deltagen.analysis.lumping computes
    now (from the emitted modules, the presets and the benchmark cycle's
    placement); `deltagen lumping --update-docs` rewrites it."""
    from deltagen.analysis import lumping

    page = ROOT / "docs" / "lumping.md"
    assert ROOT / lumping.DOC_PAGE == page
    table = lumping.documented_table(page.read_text(encoding="utf-8"))
    rows = lumping.preset_rows()
    assert table == lumping.markdown_table(rows), (
        "docs/lumping.md table is stale: run deltagen lumping --update-docs")
    for r in rows:
        assert 0 < r.cycle_rms < r.cycle_peak, r


# ------------------------------------------------------------------ status codes
def test_rod_kernels_report_status_like_the_default_model(rod_model, model, c_library):
    """Same guarantees as delta_*: a bad parameter is BAD_INPUT (NumPy and C), a
    type-2 singular (q, x) is SINGULAR, an unassembled q is UNREACHABLE, and the
    output is NaN whenever the status is not OK; statuses equal the default model's."""
    from conftest import PURE_TYPE2_ROBOT, PURE_TYPE2_STATE, no_assembly_q

    p = ROBOT_BY_NAME["autonox_rl5"]
    bad = (p[0], p[1], -0.42) + p[3:]
    q, x, qd, qdd = states(rod_model, p, n=3)
    p2, q_open = no_assembly_q()
    cases = [
        ("mass_matrix", bad, (q[0], x[0]), rod_model.BAD_INPUT),
        ("inverse_dynamics", bad, (q[0], qd[0], qdd[0]), rod_model.BAD_INPUT),
        ("mass_matrix", PURE_TYPE2_ROBOT, PURE_TYPE2_STATE, rod_model.SINGULAR),
        ("coriolis", PURE_TYPE2_ROBOT, PURE_TYPE2_STATE + (qd[0],), rod_model.SINGULAR),
        ("forward_dynamics", p2, (q_open, qd[0], qdd[0]), rod_model.UNREACHABLE),
    ]
    for name, pp, args, want in cases:
        out, status = getattr(rod_model, name + "_with_status")(pp, *args)
        _, status_lumped = getattr(model, name + "_with_status")(pp, *args)
        assert int(status) == want == int(status_lumped), (name, int(status))
        assert np.all(np.isnan(out)), name
        c_out, c_status = _wrap(c_library, "delta_rod_", name)(pp, *args)
        assert c_status == want and np.all(np.isnan(c_out)), (name, c_status)


# ------------------------------------------------------------------ the thesis's route
def test_thesis_route_leaves_a_non_symmetric_matrix(rod_model):
    """The thesis (eq. 2.12-2.14) solves the X rows of eq. 2.4 for lambda and puts it
    into the q rows with X-ddot kept as a separate quantity: tau = M_th q-ddot +
    N_th X-ddot + ..., M_th = A_qq + J^T A_Xq, N_th = A_qX + J^T A_XX (J^T =
    -Phi_q^T Phi_X^-T).  With the rod energies M_th is not symmetric (on the RL5
    |M_th - M_th^T| / |M_th| = 2e-4 .. 2e-2, against 1e-16 of rounding; asserted
    > 1e-6), the missing serial-robot property the thesis reports after (2.14).  Carrying
    the closure through, X-ddot = J q-ddot + J-dot q-dot, gives M = M_th + N_th J:
    the kernel's symmetric mass matrix, to 1e-12.  A from the NumPy energies of
    test_forces.py (polarisation), J from the kernel."""
    from test_forces import metric6

    p = ROBOT_BY_NAME["autonox_rl5"]
    q, x, _, _ = states(rod_model, p, n=40)
    a = metric6("rod", p, np.concatenate([q, x], axis=-1))
    jac = rod_model.jacobian(p, q, x)
    jt = np.swapaxes(jac, -1, -2)
    m_th = a[:, :3, :3] + jt @ a[:, 3:, :3]
    n_th = a[:, :3, 3:] + jt @ a[:, 3:, 3:]
    asym = fro(m_th - np.swapaxes(m_th, -1, -2)) / fro(m_th)
    assert np.min(asym) > 1e-6, f"M_th is nearly symmetric: {np.min(asym):.2e}"
    mass = rod_model.mass_matrix(p, q, x)
    assert np.max(fro(m_th + n_th @ jac - mass) / fro(mass)) < 1e-12
