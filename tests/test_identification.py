"""Identification: regressor kernels (tau = Y pi) and least squares (deltagen.derivation.identification).

* Y pi(p) is the emitted inverse dynamics, to round-off, on every robot;
* the base parameters are minimal: the stacked regressor has full column
  rank, and the directions of the twelve parameters that the base set hides
  (e.g. moving mass between arm and elbow at constant I and m r) leave tau
  unchanged;
* noisy torques of each model give back its base parameters within the
  standard errors identify() reports;
* the lumped model fitted to rod-model torques leaves a residual (reported),
  and no other lumped parameters fit better than the least-squares ones;
* data that do not excite a parameter, and malformed data, are refused.
"""

from __future__ import annotations

import numpy as np
import pytest

from conftest import ROBOT_BY_NAME, ROBOTS, sample_states
from deltagen.derivation import identification as idn
from deltagen.derivation import lagrange
from deltagen.derivation import rod
from deltagen.description.params import RobotParams

N = 400
SEED = 5150
DRAWS = 30


@pytest.fixture(scope="session")
def models(model, rod_model):
    """(module, energy model) of each model."""
    return {"lumped": (model, lagrange.lumped_energy_model()),
            "rod": (rod_model, rod.ROD)}


@pytest.mark.parametrize("kind", ["lumped", "rod"])
def test_regressor_times_base_parameters_is_inverse_dynamics(models, robot, kind):
    """|Y pi - tau| <= 1e-12 |tau|_max: two kernels, one quantity (measured ~3e-16)."""
    mod, energy = models[kind]
    name, p = robot
    q, _, qd, qdd = sample_states(mod, p, N, SEED)
    y = mod.regressor(p, q, qd, qdd)
    assert y.shape == (N, 3, len(energy.placeholders))
    tau = mod.inverse_dynamics(p, q, qd, qdd)
    err = np.max(np.abs(np.einsum("nik,k->ni", y, idn.base_parameters(energy, p)) - tau))
    assert err < 1e-12 * np.max(np.abs(tau)), f"{kind} {name}: {err:.2e}"


@pytest.mark.parametrize("kind", ["lumped", "rod"])
def test_base_parameters_are_identifiable(models, kind):
    """Stacked Y over seeded states has full column rank on every robot: the
    smallest singular value of the column-scaled regressor is > 1e-3 (measured
    condition numbers 3 .. 40)."""
    mod, energy = models[kind]
    for name, p in ROBOTS:
        q, _, qd, qdd = sample_states(mod, p, N, SEED)
        w = mod.regressor(p, q, qd, qdd).reshape(-1, len(energy.placeholders))
        s = np.linalg.svd(w / np.linalg.norm(w, axis=0), compute_uv=False)
        assert s[-1] > 1e-3, f"{kind} {name}: singular values {s}"


@pytest.mark.parametrize("kind", ["lumped", "rod"])
def test_hidden_directions_leave_torques_unchanged(models, kind):
    """Why the base set is smaller than the twelve parameters: moving mass t from
    the arm to the elbow (m_arm - 2t, m_elbow + t) and i_motor by -l_a^2 t / 3 keeps
    I and m r; m_plate <-> m_payload keeps m_p.  tau does not change (1e-12),
    although the parameters do by 10 %."""
    mod, _ = models[kind]
    p = ROBOT_BY_NAME["autonox_rl5"]
    v = RobotParams(*p)
    t = 0.1 * v.m_elbow
    moved = RobotParams(v.r_a, v.r_b, v.l_a, v.l_b, v.m_plate - 0.3, v.m_payload + 0.3,
                        v.m_forearm, v.m_arm - 2 * t, v.m_elbow + t,
                        v.i_motor - v.l_a ** 2 * t / 3, v.r_forearm, v.g).as_tuple()
    q, _, qd, qdd = sample_states(mod, p, N, SEED)
    tau = mod.inverse_dynamics(p, q, qd, qdd)
    assert np.max(np.abs(mod.inverse_dynamics(moved, q, qd, qdd) - tau)) < 1e-12 * np.max(
        np.abs(tau))


@pytest.mark.parametrize("kind", ["lumped", "rod"])
@pytest.mark.parametrize("name", ["autonox_rl5", "irb360_like", "clavel", "hobby_tutorial",
                                  "random0", "random5"])
def test_noisy_torques_give_back_the_parameters(models, kind, name):
    """Torques with seeded Gaussian noise of 2 % of their RMS, DRAWS times: each
    estimate within 4 reported standard errors of the truth; over the draws the
    mean within 4 sigma / sqrt(DRAWS) of the truth (no bias) and the scatter
    within [0.6, 1.5] of the reported standard error (the errors are honest);
    the residual is the noise."""
    mod, energy = models[kind]
    p = ROBOT_BY_NAME[name]
    q, _, qd, qdd = sample_states(mod, p, N, SEED + 1)
    tau = mod.inverse_dynamics(p, q, qd, qdd)
    y = mod.regressor(p, q, qd, qdd)
    truth = idn.base_parameters(energy, p)
    rng = np.random.default_rng(SEED + 2)
    sigma = 0.02 * np.sqrt(np.mean(tau ** 2))
    fits = [idn.identify(y, tau + rng.normal(0.0, sigma, tau.shape), idn.parameter_names(energy))
            for _ in range(DRAWS)]
    print(f"{kind} {name}\n{fits[0].report()}")
    est = np.array([f.estimate for f in fits])
    err = np.array([f.std_error for f in fits])
    assert np.all(np.abs(est - truth) < 4.0 * err), f"{kind} {name}: {fits[0].report()}"
    assert np.all(np.abs(est.mean(axis=0) - truth) < 4.0 * err.mean(axis=0) / np.sqrt(DRAWS))
    ratio = est.std(axis=0, ddof=1) / err.mean(axis=0)
    assert np.all((0.6 < ratio) & (ratio < 1.5)), f"{kind} {name}: scatter / std error {ratio}"
    assert all(0.015 < f.relative_residual < 0.025 for f in fits)


def test_lumped_model_fitted_to_rod_data(models):
    """The best lumped model of rod-model torques (N seeded states per preset): its
    residual is reported (measured 0.8 .. 2 % of |tau|, against 2.5 .. 3.6 % for
    Codourey's parameters), is far above round-off (the
    lumped model cannot represent the rod) and below that of Codourey's
    r_forearm = 2/3 parameters, which least squares must beat."""
    lum, lum_energy = models["lumped"]
    rod, _ = models["rod"]
    for name in ("autonox_rl5", "irb360_like", "clavel", "hobby_tutorial"):
        p = ROBOT_BY_NAME[name]
        q, _, qd, qdd = sample_states(rod, p, N, SEED + 3)
        tau = rod.inverse_dynamics(p, q, qd, qdd)
        fit = idn.identify_with_model(lum, p, q, qd, qdd, tau, idn.parameter_names(lum_energy))
        codourey = np.linalg.norm(lum.inverse_dynamics(p, q, qd, qdd) - tau) / np.linalg.norm(tau)
        print(f"{name}: lumped fit to rod data\n{fit.report()}\n"
              f"Codourey's parameters leave {100 * codourey:.3g} %")
        assert 1e-6 < fit.relative_residual < codourey


def test_unexciting_data_are_refused(models):
    """At rest the inertia column of Y is zero: identify says which parameters
    the data cannot determine, instead of returning numbers."""
    mod, energy = models["lumped"]
    p = ROBOT_BY_NAME["autonox_rl5"]
    q, _, _, _ = sample_states(mod, p, 50, SEED)
    zero = np.zeros_like(q)
    tau = mod.inverse_dynamics(p, q, zero, zero)
    with pytest.raises(ValueError, match="condition number .* do not excite I_b"):
        idn.identify_with_model(mod, p, q, zero, zero, tau, idn.parameter_names(energy))


def test_malformed_data_are_refused(models):
    mod, energy = models["rod"]
    names = idn.parameter_names(energy)
    with pytest.raises(ValueError, match=r"must be \(n, 3, 4\)"):
        idn.identify(np.zeros((5, 3, 3)), np.zeros((5, 3)), names)
    y, tau = np.ones((5, 3, 4)), np.ones((5, 3))
    tau[2, 1] = np.nan
    with pytest.raises(ValueError, match="1 of 5 samples are not finite .first at index 2"):
        idn.identify(y, tau, names)
    with pytest.raises(ValueError, match="m_arm"):
        idn.base_parameters(energy, ROBOT_BY_NAME["autonox_rl5"][:7] + (-1.0,)
                            + ROBOT_BY_NAME["autonox_rl5"][8:])


@pytest.mark.parametrize("kind", ["lumped", "rod"])
def test_identification_from_a_measured_cycle(models, kind):
    """A realistic data set: the fast benchmark cycle (deltagen.analysis.lumping.cycle, one
    period, 2001 samples) run at two headings, torques with 2 % noise.  The cycle
    excites every base parameter (condition reported, < 100); each estimate lies
    within 4 standard errors of the truth."""
    from deltagen.analysis import lumping
    from deltagen.description.params import load_preset

    mod, energy = models[kind]
    robot = load_preset("autonox_rl5")
    p = robot.as_tuple()
    ref, _ = lumping.cycle(models["lumped"][0], robot)
    turn = np.array([[np.cos(2.0), -np.sin(2.0), 0], [np.sin(2.0), np.cos(2.0), 0], [0, 0, 1]])
    x2, xd2, xdd2 = (a @ turn.T for a in (ref.x, ref.xd, ref.xdd))
    q2 = mod.ik(p, x2)
    jinv = mod.jacobian_inverse(p, q2, x2)
    qd2 = np.einsum("nij,nj->ni", jinv, xd2)
    qdd2 = np.einsum("nij,nj->ni", jinv, xdd2 - mod.jdot_qdot(p, q2, x2, qd2))
    q, qd, qdd = (np.concatenate(a) for a in ((ref.q, q2), (ref.qd, qd2), (ref.qdd, qdd2)))
    tau = mod.inverse_dynamics(p, q, qd, qdd)
    rng = np.random.default_rng(SEED + 9)
    noisy = tau + rng.normal(0.0, 0.02 * np.sqrt(np.mean(tau ** 2)), tau.shape)
    fit = idn.identify_with_model(mod, p, q, qd, qdd, noisy, idn.parameter_names(energy))
    print(f"{kind}, two benchmark cycles:\n{fit.report()}")
    truth = idn.base_parameters(energy, p)
    assert fit.condition < 100
    assert np.all(np.abs(fit.estimate - truth) < 4.0 * fit.std_error), fit.report()


def test_friction_is_identified_beside_the_base_parameters(models):
    """Rod-model torques plus joint friction (f_v = 2 N m s/rad, f_c = 3 N m) and 1 %
    noise on the RL5: without friction columns the residual is far above the noise
    and the estimates are off by more than 5 % (measured: residual 14 %, m_f off
    by 24 %); with them the residual is the noise and every parameter, friction
    included, lies within 4 standard errors of the truth."""
    mod, energy = models["rod"]
    p = ROBOT_BY_NAME["autonox_rl5"]
    q, _, qd, qdd = sample_states(mod, p, N, SEED + 6)
    tau = mod.inverse_dynamics(p, q, qd, qdd) + 2.0 * qd + 3.0 * np.sign(qd)
    rng = np.random.default_rng(SEED + 7)
    tau = tau + rng.normal(0.0, 0.01 * np.sqrt(np.mean(tau ** 2)), tau.shape)
    names = idn.parameter_names(energy)
    truth = idn.base_parameters(energy, p)
    plain = idn.identify_with_model(mod, p, q, qd, qdd, tau, names)
    fit = idn.identify_with_model(mod, p, q, qd, qdd, tau, names, friction=True)
    print(f"{plain.report()}\n{fit.report()}")
    assert plain.relative_residual > 5 * fit.relative_residual
    assert np.max(np.abs(plain.estimate - truth) / truth) > 0.05
    assert 0.008 < fit.relative_residual < 0.012
    assert fit.names[-2:] == idn.FRICTION_NAMES
    want = np.concatenate([truth, [2.0, 3.0]])
    assert np.all(np.abs(fit.estimate - want) < 4 * fit.std_error), fit.report()
