"""Friction identified from a simulated run and compensated in the feedforward
(deltagen.control.friction.fit_friction, experiments.identify_friction), and
Codourey's plain PD beside the decoupled laws (TrackingSetup.plain)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from conftest import ROBOT_BY_NAME
from deltagen.control.controllers import lumped_masses
from deltagen.control.experiments import TrackingSetup, identify_friction, run_tracking
from deltagen.control.friction import FrictionConfig
from deltagen.description.params import RobotParams

RL5 = RobotParams(*ROBOT_BY_NAME["autonox_rl5"])
TRUE = FrictionConfig(viscous=3.0, coulomb=6.0)
BASE = TrackingSetup(RL5, cycle_time=0.4, cycles=1, plant_model="delta_model")
WITH = replace(BASE, plant=replace(BASE.plant, friction=TRUE))


@pytest.fixture(scope="module")
def fit():
    return identify_friction(WITH)


def _factor(res, kind="ff-dyn-shift"):
    rms = {r["controller"]: r["rms_joint_mrad"] for r in res.table}
    return rms["pd"] / rms[kind], rms


def test_the_fit_recovers_the_plants_friction_and_payload(fit):
    assert fit.friction.viscous == pytest.approx(TRUE.viscous, rel=0.06)  # measured +4 %
    assert fit.friction.coulomb == pytest.approx(TRUE.coulomb, rel=0.06)  # measured -3 %
    true = lumped_masses(replace(RL5, m_payload=0.5).as_tuple())
    assert fit.base[0] == pytest.approx(float(true["I_b"]), rel=0.02)
    assert fit.base[1] == pytest.approx(float(true["m_nt"]), rel=0.05)  # the unknown 0.5 kg found
    assert fit.condition < 100.0


def test_a_fit_without_friction_finds_almost_none():
    quiet = identify_friction(BASE)
    assert quiet.friction.viscous < 0.1 * TRUE.viscous
    assert quiet.friction.coulomb < 0.1 * TRUE.coulomb


def test_unmodelled_friction_lowers_the_factor_and_compensation_restores_it(fit):
    """Friction is a torque the feedforward laws lack and the PD, whose error is
    already large, hardly notices: the Fig. 6 factor drops; the identified
    friction in the feedforward brings it back (within 10 %)."""
    f_none, rms_none = _factor(run_tracking(BASE))
    f_fr, rms_fr = _factor(run_tracking(WITH))
    f_comp, rms_comp = _factor(run_tracking(replace(WITH, friction_compensation=fit.friction)))
    rise_pd = rms_fr["pd"] / rms_none["pd"]
    rise_ff = rms_fr["ff-dyn-shift"] / rms_none["ff-dyn-shift"]
    assert rise_ff > 2.0 * rise_pd
    assert f_fr < 0.5 * f_none
    assert f_comp == pytest.approx(f_none, rel=0.1)
    assert rms_comp["pd"] == rms_fr["pd"]  # the PD is not compensated


def test_plain_pd_beside_decoupled_feedforward():
    both = run_tracking(BASE)
    plain = run_tracking(replace(BASE, plain=("pd",)))
    for b, kind in enumerate(BASE.kinds):
        same = np.array_equal(both.q[b], plain.q[b])
        assert same == (kind != "pd"), kind
    with pytest.raises(ValueError, match=r"TrackingSetup.plain = \('bogus',\)"):
        replace(BASE, plain=("bogus",))


def test_fit_refuses_bad_samples_naming_them(model):
    from deltagen.control.friction import fit_friction

    t = np.arange(50) * 1e-3
    with pytest.raises(ValueError, match=r"t \(50,\), q \(50, 2\)"):
        fit_friction(model, RL5.as_tuple(), t, np.zeros((50, 2)), np.zeros((50, 2)), ("a",))
    with pytest.raises(ValueError, match="span = 30 with 50 samples"):
        fit_friction(model, RL5.as_tuple(), t, np.zeros((50, 3)), np.zeros((50, 3)), ("a",),
                     span=30)
    still = np.tile(np.array([0.3, 0.5, 0.4]), (50, 1))
    with pytest.raises(ValueError, match="condition number|fewer than the 5 parameters"):
        fit_friction(model, RL5.as_tuple(), t, still, np.zeros((50, 3)), ("a", "b", "c"))
