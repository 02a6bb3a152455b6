"""MuJoCo as an independent peer of the emitted linear Delta (deltagen.peers.mujoco_linear).

MuJoCo gets slide-jointed carriages, a translating plate and tendon forearms
held at l_b from the nine parameters and does its own dynamics; nothing of the
derivation is shared.  As for the rotary Delta (test_mujoco.py), MuJoCo's
soft equality constraints make single accelerations differ right after a state
is set, so the comparison is of trajectories: q(t) of MuJoCo (RK4, steps dt and
dt/2) against RK4 of the emitted forward dynamics (step 0.5 ms), whose
difference must be MuJoCo's own step error (falling as dt^2).
Robots: the Rostock preset (converted from its Klipper configuration) and
three canonical linear Deltas of tests/conftest.py; states from its seeded
linear sampler.
"""

from __future__ import annotations

import functools

import mujoco
import numpy as np
import pytest

from conftest import LINEAR_ROBOTS, ROOT, load_numpy_model, sample_linear_states
from deltagen.description.klipper_file import LINEAR_PARAM_NAMES, import_klipper
from deltagen.description.params import tomllib
from deltagen.peers import mujoco_linear as ml
from deltagen.peers.mjcf import SimOptions
from deltagen.peers.mjcf_linear import linear_mjcf

LINEAR_MODEL = ROOT / "generated" / "python" / "delta_linear_model.py"
ROSTOCK = ROOT / "tests" / "data" / "klipper" / "seemecnc_rostock_max_v2.cfg"
T_END = 0.25
DT_REF = 5e-4
STEPS = (1e-4, 5e-5)
#: Stated tolerances (m) of MuJoCo against the emitted model over 0.25 s: with step
#: 0.1 ms (measured worst 1.5e-7 m, printer_small falling; <= 1.5e-8 m driven) and
#: after Richardson extrapolation over its step (measured worst 2.1e-9 m).
TRAJ_TOL = 1e-6
EXTRAP_TOL = 1e-8


def rostock():
    text = import_klipper(ROSTOCK).text
    params = tomllib.loads(text)["params"]
    return tuple(params[n] for n in LINEAR_PARAM_NAMES)


ROBOTS = {"rostock": rostock(),
          **{n: p for n, p in LINEAR_ROBOTS if n in ("printer_small", "large_rails",
                                                     "linear_random0")}}


@functools.lru_cache(maxsize=None)
def linear_model():
    assert LINEAR_MODEL.is_file(), f"{LINEAR_MODEL} is not emitted (deltagen generate)"
    return load_numpy_model(LINEAR_MODEL, "delta_linear_model")


def states(p, n, seed):
    """(q, x, qd) of the canonical seeded linear sampler."""
    q, x, qd, _ = sample_linear_states(p, n, seed)
    return q, x, qd


def start_state(p):
    """The sampled state nearest the axis, its rates halved (<= 0.25 m/s)."""
    q, x, qd, _ = sample_linear_states(p, 200, 3)
    k = int(np.argmin(np.linalg.norm(x[:, :2], axis=-1)))
    return np.array(q[k]), np.array(qd[k]) / 2.0


@pytest.mark.parametrize("name", ROBOTS)
def test_closed_state_is_the_emitted_fk(name):
    """MuJoCo's own Newton closure puts the plate where the emitted fk does (1e-12 l_b)."""
    p = ROBOTS[name]
    sim = ml.LinearDeltaSim(p)
    q, x, qd = states(p, 8, 11)
    for k in range(len(q)):
        sim.set_state(q[k], qd[k])
        assert sim.closure_residual() < 1e-12 * p[2]
        np.testing.assert_allclose(sim.plate_position(), x[k], atol=1e-12 * p[2])
        np.testing.assert_array_equal(sim.joint_state()[0], q[k])


def rigid_accelerations(sim):
    """q-ddot of MuJoCo's model with rigid closures at rest (as in test_mujoco.py)."""
    m, d = sim.model, sim.data
    mujoco.mj_forward(m, d)
    mass = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, mass, d.qM)
    _, jac = sim._equality()
    a0 = d.qacc_smooth.copy()
    minv_jt = np.linalg.solve(mass, jac.T)
    return a0 + minv_jt @ np.linalg.solve(jac @ minv_jt, -jac @ a0)


@pytest.mark.parametrize("name", ROBOTS)
def test_static_holding_force_and_forearm_forces(name):
    """At rest with the emitted gravity(q) on the carriages MuJoCo's rigid model does
    not accelerate (< 1e-9 g), and its tendon forces are the emitted forearm_force
    to 1e-3 (MuJoCo's force leak 1 - solimp[0] = 1e-4)."""
    p = ROBOTS[name]
    lin = linear_model()
    sim = ml.LinearDeltaSim(p)
    q, x, _ = states(p, 5, 12)
    for k in range(len(q)):
        sim.set_state(q[k], np.zeros(3))
        sim.data.ctrl[:] = lin.gravity(p, q[k], x[k])
        qdd = rigid_accelerations(sim)[sim._arm_dof]
        assert np.max(np.abs(qdd)) < 1e-9 * p[8], f"{name}: q-ddot {qdd}"
        f = lin.forearm_force(p, q[k], np.zeros(3), np.zeros(3))
        assert np.max(np.abs(sim.forearm_forces() - f)) < 1e-3 * np.max(np.abs(f))


def force_law(p, q0, driven):
    """Carriage forces f(t) (N): zero, or the holding force with two sinusoids."""
    if not driven:
        return lambda t: np.zeros(3)
    lin = linear_model()
    g0 = lin.gravity(p, q0, lin.fk(p, q0))
    amp = 0.2 * np.max(np.abs(g0))
    phase = np.array([0.0, 2.0, 4.0])
    return lambda t: g0 * (0.8 + 0.3 * np.sin(25.0 * t)) + amp * np.sin(40.0 * t + phase)


def reference_rk4(p, q, qd, force, t_end=T_END, dt=DT_REF):
    """RK4 of the emitted forward dynamics; q at every step (steps + 1, 3)."""
    lin = linear_model()
    out = [q]
    for k in range(int(round(t_end / dt))):
        t = k * dt

        def f(tt, q_, v_):
            return v_, lin.forward_dynamics(p, q_, v_, force(tt))
        k1 = f(t, q, qd)
        k2 = f(t + dt / 2, q + dt / 2 * k1[0], qd + dt / 2 * k1[1])
        k3 = f(t + dt / 2, q + dt / 2 * k2[0], qd + dt / 2 * k2[1])
        k4 = f(t + dt, q + dt * k3[0], qd + dt * k3[1])
        q = q + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        qd = qd + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        out.append(q)
    return np.array(out)


CASES = [(name, driven) for name in ROBOTS for driven in (False, True)]
CASE_IDS = [f"{n}-{'driven' if d else 'free'}" for n, d in CASES]


@functools.lru_cache(maxsize=None)
def runs(case, r_forearm=None):
    """(emitted reference, MuJoCo at each of STEPS): q(t) (n_t, 3) each.  The free
    case starts with carriage rates of 0.3 m/s, so the plate moves as it falls."""
    name, driven = case
    p = ROBOTS[name]
    q0, qd0 = start_state(p)
    qd0 = qd0 if driven else np.array([0.3, -0.3, 0.1])
    force = force_law(p, q0, driven)
    p_ref = p if r_forearm is None else p[:7] + (r_forearm,) + p[8:]
    ref = reference_rk4(p_ref, q0, qd0, force)
    sims = []
    for dt in STEPS:
        sim = ml.LinearDeltaSim(p, "lumped", SimOptions(timestep=dt, solref=(2 * dt, 1.0)))
        sims.append(sim.simulate(q0, qd0, lambda t, q_, qd_: force(t), T_END,
                                 every=int(round(DT_REF / dt))).q)
    return (ref, *sims)


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_trajectories_follow_mujoco(case):
    """MuJoCo's difference to the emitted model is its own discretisation: it falls
    4x from dt to dt/2 (second order) and the extrapolation (4 q_dt/2 - q_dt)/3
    lies within EXTRAP_TOL of the emitted trajectory."""
    ref, q_dt, q_half = runs(case)
    assert ref.shape == q_dt.shape == q_half.shape and np.all(np.isfinite(ref))
    err_dt = float(np.max(np.abs(q_dt - ref)))
    err_half = float(np.max(np.abs(q_half - ref)))
    err_ext = float(np.max(np.abs((4 * q_half - q_dt) / 3 - ref)))
    travel = float(np.max(np.abs((ref - ref[0]) - (ref - ref[0]).mean(axis=-1, keepdims=True))))
    print(f"{case}: {err_dt:.1e} / {err_half:.1e} / extrapolated {err_ext:.1e} m, "
          f"{travel:.3f} m of travel apart from a common fall")
    assert travel > 0.01, "the carriages hardly move relative to each other"
    assert err_dt < TRAJ_TOL, f"{case}: MuJoCo and the emitted model part by {err_dt:.2e} m"
    estimate = 4.0 / 3.0 * float(np.max(np.abs(q_dt - q_half)))
    assert err_dt < 1.1 * estimate + 1e-10, "the difference is not MuJoCo's step error"
    assert err_half < err_dt / 3.0, "the difference does not shrink as dt^2"
    assert err_ext < EXTRAP_TOL, f"{case}: extrapolated difference {err_ext:.2e} m"


@pytest.mark.parametrize("case", [c for c in CASES if c[1]], ids=lambda c: c[0])
def test_comparison_tells_lumping_apart(case):
    """The comparison sees the forearm lumping: the emitted model with another
    r_forearm (0 for the robot's above 1/4, else 1) lies farther from MuJoCo than
    100x its own difference."""
    ref, q_dt, _ = runs(case)
    other = runs(case, r_forearm=0.0 if ROBOTS[case[0]][7] > 0.25 else 1.0)[0]
    assert np.max(np.abs(q_dt - other)) > 100 * np.max(np.abs(q_dt - ref))


def test_bad_robots_are_refused():
    with pytest.raises(ValueError, match="a linear Delta has 9 parameters"):
        linear_mjcf(ROBOTS["rostock"][:8])
    with pytest.raises(ValueError, match="l_b = nan: must be finite"):
        linear_mjcf(ROBOTS["rostock"][:2] + (float("nan"),) + ROBOTS["rostock"][3:])
    with pytest.raises(ValueError, match="r_a - r_b = 0.0 m"):
        linear_mjcf((0.1, 0.1) + ROBOTS["rostock"][2:])
    sim = ml.LinearDeltaSim(ROBOTS["rostock"])
    with pytest.raises(ValueError, match=r"q = .*3 finite numbers \(m\)"):
        sim.set_state([0.3, np.nan, 0.3], np.zeros(3))


# ------------------------------------------------------------------ forearms as rods
@pytest.mark.parametrize("name", ROBOTS)
def test_half_lumping_holds_rods_exactly(name):
    """A uniform rod's weight acts at its middle, so the lumped gravity with
    r_forearm = 1/2 holds MuJoCo's rod flavour (forearms as rods on universal joints)
    still: its rigid-closure q-ddot < 1e-9 g; with r_forearm = 2/3 it does not
    (> 1e-3 g: a sixth of the forearm's weight sits at the wrong end)."""
    p = ROBOTS[name]
    lin = linear_model()
    sim = ml.LinearDeltaSim(p, "rod")
    q, x, _ = states(p, 5, 13)
    for k in range(len(q)):
        sim.set_state(q[k], np.zeros(3))
        assert sim.closure_residual() < 1e-12 * p[2]
        for r, exact in ((0.5, True), (2.0 / 3.0, False)):
            sim.data.ctrl[:] = lin.gravity(p[:7] + (r,) + p[8:], q[k], x[k])
            qdd = np.max(np.abs(rigid_accelerations(sim)[sim._arm_dof]))
            assert (qdd < 1e-9 * p[8]) if exact else (qdd > 1e-3 * p[8]), (name, r, qdd)


@pytest.mark.parametrize("case", CASES, ids=CASE_IDS)
def test_lumped_model_against_rods(case):
    """How far the lumped model is from forearms as rods over 0.25 s.  Measured with
    r_forearm = 1/2: 6.0e-6 to 8.3e-4 m falling, 5.9e-4 to 1.3e-3 m driven (the
    Rostock 9.3e-5 and 1.2e-3 m); with 2/3: 5.6e-4 to 2.2e-3 m falling (2.6 to 180
    times farther), 5.4e-4 to 1.6e-3 m driven (0.9 to 1.3 times).  Asserted for
    1/2: below 5e-3 m, and over 100 times MuJoCo's own step error, so the
    comparison measures the model, not MuJoCo."""
    name, driven = case
    p = ROBOTS[name]
    q0, qd0 = start_state(p)
    qd0 = qd0 if driven else np.array([0.3, -0.3, 0.1])
    force = force_law(p, q0, driven)
    rods = []
    for dt in STEPS:
        sim = ml.LinearDeltaSim(p, "rod", SimOptions(timestep=dt, solref=(2 * dt, 1.0)))
        rods.append(sim.simulate(q0, qd0, lambda t, q_, qd_: force(t), T_END,
                                 every=int(round(DT_REF / dt))).q)
    step_error = float(np.max(np.abs(rods[0] - rods[1])))
    half, codourey = (float(np.max(np.abs(
        reference_rk4(p[:7] + (r,) + p[8:], q0, qd0, force) - rods[1]))) for r in (0.5, 2 / 3))
    print(f"{case}: lumped {half:.2e} m (r = 1/2), {codourey:.2e} m (r = 2/3) from rods; "
          f"MuJoCo's step {step_error:.1e} m")
    assert 100 * step_error < half < 5e-3


def test_rod_flavour_refusals():
    p = ROBOTS["rostock"]
    with pytest.raises(ValueError, match="m_forearm = 0.0 kg: the rod flavour needs"):
        linear_mjcf(p[:5] + (0.0,) + p[6:], "rod")
    with pytest.raises(ValueError, match="kind = 'spring'"):
        linear_mjcf(p, "spring")
    with pytest.raises(ValueError, match="only the lumped flavour"):
        ml.LinearDeltaSim(p, "rod").forearm_forces()


# ------------------------------------------------------------------ export-mjcf
@pytest.mark.parametrize("kind", ml.KINDS)
def test_exported_file_opens_closed_and_at_rest(tmp_path, kind):
    """deltagen export-mjcf of the linear preset writes a file that MuJoCo loads; at its
    key "home" the loops are closed (1e-12 m), the plate at fk(q), ctrl the emitted
    gravity (r_forearm = 1/2 for rods), and the rigid-closure acceleration < 1e-9 g."""
    from deltagen.cli.app import main

    out = tmp_path / f"rostock_{kind}.xml"
    assert main(["export-mjcf", "--preset", "seemecnc_rostock_max_v2", "--model", kind,
                 "--out", str(out)]) == 0
    m = mujoco.MjModel.from_xml_path(str(out))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_forward(m, d)
    p = ROBOTS["rostock"]
    lin = linear_model()
    arms = [int(m.joint(f"q{i}").qposadr[0]) for i in range(3)]
    plate = [int(m.joint(f"plate_{a}").qposadr[0]) for a in "xyz"]
    eq = d.efc_type[: d.nefc] == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    assert eq.sum() == (9 if kind == "rod" else 3)
    assert np.max(np.abs(d.efc_pos[: d.nefc][eq])) < 1e-12
    q = d.qpos[arms]
    np.testing.assert_allclose(d.qpos[plate], lin.fk(p, q), atol=1e-12)
    r = p[7] if kind == "lumped" else 0.5
    np.testing.assert_allclose(d.ctrl, lin.gravity(p[:7] + (r,) + p[8:], q, lin.fk(p, q)),
                               rtol=1e-12)
    sim = ml.LinearDeltaSim(p, kind)
    sim.data.qpos[:], sim.data.ctrl[:] = d.qpos, d.ctrl
    qdd = rigid_accelerations(sim)[sim._arm_dof]
    assert np.max(np.abs(qdd)) < 1e-9 * p[8], qdd
