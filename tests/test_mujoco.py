"""MuJoCo as an independent peer of both emitted models (deltagen.peers.mujoco_model).

MuJoCo gets bodies, joints and closure constraints from the twelve parameters
and does its own dynamics; nothing of the derivation is shared.

Why trajectories and not single accelerations: MuJoCo's equality constraints
are soft.  It solves J q-ddot = a_ref = -b J q-dot - k r for the constraint
rows, without the J-dot q-dot term of the exact constraint acceleration, and
gives up a share 1 - d (d <= 0.9999) of the constraint force.  Right after a
state is set on the constraint manifold its accelerations are off by
percent; along a trajectory the stabilisation (time constant 2 steps = 0.2 ms)
settles the residual r at ~ J-dot q-dot / k ~ 1e-7 m, which supplies the
missing term, and the motion follows the exact dynamics up to O(dt^2, 1 - d).
So the comparison is: q(t) of MuJoCo (RK4, dt = 0.1 ms) against q(t) of the
emitted forward dynamics (RK4, dt = 0.5 ms, ~1e-9 rad on its own).
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np
import pytest

from conftest import ROBOT_BY_NAME, load_numpy_model, load_rod_model, sample_states
from deltagen.peers import mujoco_model as mm

ROBOTS = ["autonox_rl5", "clavel", "random1"]
T_END = 0.25
DT_REF = 5e-4
#: Stated tolerance (rad) of MuJoCo (step 0.1 ms) against the emitted models over
#: 0.25 s.  Measured worst: 3.1e-5 rad on the light Clavel's free fall (1.4 rad,
#: ending in a poorly conditioned region, which amplifies MuJoCo's step error),
#: <= 8e-8 rad on every other case.
TRAJ_TOL = 1e-4
#: After Richardson extrapolation over MuJoCo's step: measured <= 1.7e-7 rad
#: (Clavel free fall, third-order terms), <= 7e-10 rad elsewhere.
EXTRAP_TOL = 1e-6


@pytest.fixture(scope="module")
def modules(model, rod_model):
    return {"lumped": model, "rod": rod_model}


def start_state(mod, p, seed=3):
    """A seeded state near the middle of the workspace with moderate rates (<= 1 rad/s)."""
    q, _, qd, _ = sample_states(mod, p, 200, seed)
    k = int(np.argmin(np.max(np.abs(q - 0.35), axis=-1)))
    return np.array(q[k]), np.array(qd[k]) / 3.0


def torque_law(mod, p, q0, driven):
    """tau(t): zero, or a gravity-scaled base with two sinusoids (function of t only)."""
    if not driven:
        return lambda t: np.zeros(3)
    g0 = mod.gravity(p, q0, mod.fk(p, q0))
    amp = 0.2 * np.max(np.abs(g0))
    phase = np.array([0.0, 2.0, 4.0])
    return lambda t: g0 * (0.8 + 0.3 * np.sin(25.0 * t)) + amp * np.sin(40.0 * t + phase)


def reference_rk4(mod, p, q, qd, torque, t_end=T_END, dt=DT_REF):
    """RK4 of the emitted forward dynamics, tau(t) at the stage times; (steps+1, 3)."""
    out = [q]
    for k in range(int(round(t_end / dt))):
        t = k * dt

        def f(tt, q_, v_):
            return v_, mod.forward_dynamics(p, q_, v_, torque(tt))
        k1 = f(t, q, qd)
        k2 = f(t + dt / 2, q + dt / 2 * k1[0], qd + dt / 2 * k1[1])
        k3 = f(t + dt / 2, q + dt / 2 * k2[0], qd + dt / 2 * k2[1])
        k4 = f(t + dt, q + dt * k3[0], qd + dt * k3[1])
        q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        qd = qd + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        out.append(q)
    return np.array(out)


@pytest.mark.parametrize("kind", mm.KINDS)
@pytest.mark.parametrize("name", ROBOTS)
def test_closed_state_is_the_emitted_fk(modules, kind, name):
    """MuJoCo's own Newton closure puts the plate where the emitted fk does (1e-12 l_b)."""
    p = ROBOT_BY_NAME[name]
    mod = modules[kind]
    sim = mm.DeltaSim(p, kind)
    q, x, qd, _ = sample_states(mod, p, 8, 11)
    for k in range(len(q)):
        sim.set_state(q[k], qd[k])
        assert sim.closure_residual() < 1e-12 * p[3]
        np.testing.assert_allclose(sim.plate_position(), x[k], atol=1e-12 * p[3])
        q_mj, qd_mj = sim.joint_state()
        np.testing.assert_array_equal(q_mj, q[k])
        np.testing.assert_array_equal(qd_mj, qd[k])


def rigid_accelerations(sim):
    """q-ddot of MuJoCo's model with its closures made rigid, at rest (J-dot q-dot = 0):
    a = a0 + M^-1 J^T (J M^-1 J^T)^-1 (0 - J a0), a0 = MuJoCo's unconstrained
    acceleration, M and J MuJoCo's mass matrix and constraint Jacobian."""
    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)
    mass = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, mass, d.qM)
    _, jac = sim._equality()
    a0 = d.qacc_smooth.copy()
    minv_jt = np.linalg.solve(mass, jac.T)
    lam = np.linalg.solve(jac @ minv_jt, -jac @ a0)
    return a0 + minv_jt @ lam


@pytest.mark.parametrize("kind", mm.KINDS)
@pytest.mark.parametrize("name", ROBOTS)
def test_static_holding_torque_and_forces(modules, kind, name):
    """At rest with tau = the emitted gravity(q): MuJoCo's model with rigid closures
    does not accelerate (|q-ddot| < 1e-9 g / l_a; measured 1.2e-13, rounding), and
    MuJoCo's soft forearm forces are the emitted ones to 1e-3 (its force leak
    (1 - d)/d = 1e-4 times the constraint's diagApprox; measured <= 3.1e-4).  MuJoCo's own
    q-ddot is not asserted: the same leak moves the arms by up to 2.3e-4 g / l_a
    for the rod flavour (its connect rows have 4x the diagApprox of the tendons)."""
    p = ROBOT_BY_NAME[name]
    mod = modules[kind]
    sim = mm.DeltaSim(p, kind)
    q, x, _, _ = sample_states(mod, p, 5, 12)
    for k in range(len(q)):
        sim.set_state(q[k], np.zeros(3))
        sim.data.ctrl[:] = mod.gravity(p, q[k], x[k])
        qdd = rigid_accelerations(sim)[sim._arm_dof]
        assert np.max(np.abs(qdd)) < 1e-9 * p[11] / p[2], f"{kind} {name}: q-ddot {qdd}"
        f_mj = sim.forearm_forces()
        f = mod.forearm_force(p, q[k], np.zeros(3), np.zeros(3))
        assert np.max(np.abs(f_mj - f)) < 1e-3 * np.max(np.abs(f)), f"{f_mj} vs {f}"


CASES = [(name, driven) for name in ROBOTS for driven in (False, True)]
CASE_IDS = [f"{n}-{'driven' if d else 'free'}" for n, d in CASES]
STEPS = (1e-4, 5e-5)  # MuJoCo time steps (s); solref time constant 2 steps


def _batched(cases, modules, kind):
    """Start states, torque laws and the emitted reference for all cases at once
    (the NumPy kernels broadcast over p as well as over states).  The torque law
    is the same for both models (built on the lumped model's gravity)."""
    mod = modules[kind]
    ps = [ROBOT_BY_NAME[n] for n, _ in cases]
    starts = [start_state(mod, p) for p in ps]
    q0 = np.array([s[0] for s in starts])
    qd0 = np.array([s[1] for s in starts])
    pb = tuple(np.array(col) for col in zip(*ps))
    g0 = modules["lumped"].gravity(pb, q0, mod.fk(pb, q0))
    on = np.array([float(d) for _, d in cases])[:, None]
    amp = 0.2 * np.max(np.abs(g0), axis=-1, keepdims=True)
    phase = np.array([0.0, 2.0, 4.0])

    def torque(t):
        return on * (g0 * (0.8 + 0.3 * np.sin(25.0 * t)) + amp * np.sin(40.0 * t + phase))
    return ps, q0, qd0, torque, reference_rk4(mod, pb, q0, qd0, torque)


@functools.lru_cache(maxsize=None)
def _runs(kind):
    """(reference, MuJoCo at each of STEPS) trajectories of every case: (n_t, 3) each."""
    modules = {"lumped": load_numpy_model(), "rod": load_rod_model()}
    ps, q0, qd0, torque, ref = _batched(CASES, modules, kind)
    out = {}
    for k, case in enumerate(CASES):
        sims = []
        for dt in STEPS:
            sim = mm.DeltaSim(ps[k], kind, mm.SimOptions(timestep=dt, solref=(2 * dt, 1.0)))
            every = int(round(DT_REF / dt))
            sims.append(sim.simulate(q0[k], qd0[k], lambda t, q, qd: torque(t)[k], T_END,
                                     every=every).q)
        out[case] = (ref[:, k], *sims)
    return out


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
@pytest.mark.parametrize("kind", mm.KINDS)
def test_trajectories_follow_mujoco(kind, case):
    """MuJoCo's error is its own discretisation: with steps dt and dt/2, the
    difference to the emitted model falls 4x (second order), and the
    Richardson extrapolation (4 q_dt/2 - q_dt)/3 lies within EXTRAP_TOL of it."""
    ref, q_dt, q_half = _runs(kind)[case]
    assert ref.shape == q_dt.shape == q_half.shape and np.all(np.isfinite(ref))
    err_dt = float(np.max(np.abs(q_dt - ref)))
    err_half = float(np.max(np.abs(q_half - ref)))
    err_ext = float(np.max(np.abs((4 * q_half - q_dt) / 3 - ref)))
    travel = float(np.max(np.abs(ref - ref[0])))
    print(f"{kind} {case}: {err_dt:.1e} / {err_half:.1e} / extrapolated {err_ext:.1e} rad "
          f"over {travel:.2f} rad")
    assert travel > 0.1, "the trajectory hardly moves"
    assert err_dt < TRAJ_TOL, f"{kind} {case}: MuJoCo and the emitted model part by {err_dt:.2e}"
    estimate = 4.0 / 3.0 * float(np.max(np.abs(q_dt - q_half)))
    assert err_dt < 1.1 * estimate + 1e-9, "the difference is not MuJoCo's step error"
    assert err_half < err_dt / 3.0, "the difference does not shrink as dt^2"
    assert err_ext < EXTRAP_TOL, f"{kind} {case}: extrapolated difference {err_ext:.2e} rad"


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_comparison_tells_the_models_apart(case):
    """The comparison can tell the models apart: the lumped model's trajectory is
    farther from MuJoCo's rod model than 100x the rod model's own difference."""
    ref, q_dt, _ = _runs("rod")[case]
    other = _runs("lumped")[case][0]
    own = float(np.max(np.abs(q_dt - ref)))
    assert np.max(np.abs(q_dt - other)) > 100 * own


@pytest.mark.parametrize("kind", mm.KINDS)
def test_forces_along_a_trajectory(modules, kind):
    """Mid-trajectory (stabilisation settled), MuJoCo's forearm forces against the
    emitted forearm_force at MuJoCo's (q, q-dot, q-ddot): relative 5e-3 of the
    largest (measured ~1.3e-3 with RK4: the residual r ~ 1e-7 m of the soft
    constraints and the 1e-4 force leak)."""
    p = ROBOT_BY_NAME["autonox_rl5"]
    mod = modules[kind]
    q0, qd0 = start_state(mod, p)
    qd0 = 3.0 * qd0
    torque = torque_law(mod, p, q0, True)
    sim = mm.DeltaSim(p, kind)
    sim.set_state(q0, qd0)
    worst = 0.0
    for k in range(1, 2001):
        sim.step(torque(k * sim.model.opt.timestep))
        if k % 500 == 0:
            q, qd = sim.joint_state()
            f = mod.forearm_force(p, q, qd, sim.joint_accelerations())
            worst = max(worst, float(np.max(np.abs(sim.forearm_forces() - f)) / np.max(np.abs(f))))
    print(f"{kind}: forces differ by {worst:.2e} of the largest")
    assert worst < 5e-3


def test_bad_kind_is_refused():
    with pytest.raises(ValueError, match="kind = 'springy'"):
        mm.mjcf(ROBOT_BY_NAME["autonox_rl5"], "springy")


def test_bad_states_are_refused():
    """A malformed q names itself; a q where the loops cannot close says so."""
    sim = mm.DeltaSim(ROBOT_BY_NAME["autonox_rl5"], "rod")
    with pytest.raises(ValueError, match=r"q = .*3 finite numbers \(rad\)"):
        sim.set_state([0.1, np.nan, 0.2], np.zeros(3))
    with pytest.raises(ValueError, match="qd = "):
        sim.set_state(np.zeros(3), np.zeros(2))
    with pytest.raises(RuntimeError, match="loops do not close"):
        sim.set_state(np.array([0.0, np.pi, 0.0]), np.zeros(3))


def test_massless_forearms_need_the_lumped_flavour():
    """The rod flavour refuses m_forearm = 0 by name; the lumped flavour (tendons)
    simulates it and follows the emitted lumped model: 0.1 s of free fall, 0.06 rad
    of travel, measured 4e-10 rad apart (the tendons are stiff and there is no
    forearm inertia to lump); asserted 1e-8 rad (a 0.1 % error in q-ddot gives 6e-5)."""
    p = ROBOT_BY_NAME["autonox_rl5"]
    light = p[:6] + (0.0,) + p[7:]
    with pytest.raises(ValueError, match="m_forearm = 0.0 kg.*kind='lumped'"):
        mm.mjcf(light, "rod")
    sim = mm.DeltaSim(light, "lumped")
    q0, qd0 = np.full(3, 0.4), np.zeros(3)
    traj = sim.simulate(q0, qd0, lambda t, q, qd: np.zeros(3), 0.1, every=5)
    mod = load_numpy_model()
    ref = reference_rk4(mod, light, q0, qd0, lambda t: np.zeros(3), t_end=0.1)
    err = np.max(np.abs(traj.q - ref))
    assert err < 1e-8, f"massless forearms: MuJoCo and the emitted model part by {err:.2e} rad"
