"""The Python layer of the four-axis Delta (FourAxisDelta) and the presets of every
family class (Delta, LinearDelta, FourAxisDelta .from_preset)."""

import dataclasses

import numpy as np
import pytest

from conftest import FOUR_AXIS_ROBOTS, LINEAR_ROBOTS, sample_states4
from deltagen.api import BadInputError, Delta, SingularError, UnreachableError
from deltagen.description.four_axis_params import FOUR_AXIS_PARAM_NAMES, FourAxisRobotParams
from deltagen.description.linear_params import LinearRobotParams
from deltagen.description.params import RobotDescriptionError
from deltagen.four_axis_api import FourAxisDelta
from deltagen.linear_api import LinearDelta

NAME, P4 = FOUR_AXIS_ROBOTS[0]


def _robot(**changes) -> FourAxisDelta:
    fields = {**dict(zip(FOUR_AXIS_PARAM_NAMES, P4)), **changes}
    return FourAxisDelta(FourAxisRobotParams(**fields))


@pytest.mark.parametrize("name,p4", FOUR_AXIS_ROBOTS[:4], ids=[n for n, _ in FOUR_AXIS_ROBOTS[:4]])
def test_methods_are_the_kernels_on_4_vectors(name, p4, model4):
    robot = FourAxisDelta(FourAxisRobotParams(*p4))
    q, x, qd, qdd = sample_states4(p4, 8, 3)
    np.testing.assert_array_equal(robot.ik(x), model4.ik(p4, x))
    np.testing.assert_array_equal(robot.fk(q), model4.fk(p4, q))
    assert robot.mass_matrix(q).shape == (8, 4, 4)
    np.testing.assert_array_equal(robot.mass_matrix(q, x), model4.mass_matrix(p4, q, x))
    tau = robot.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(robot.forward_dynamics(q, qd, tau), qdd, rtol=1e-8, atol=1e-8)
    assert robot.singularity_measures(q).shape == (8, 4)
    assert set(robot.kernel_names()) >= {"ik", "fk", "control_terms",
                                         "forward_dynamics_derivatives"}


def test_ik_out_of_reach_names_the_arm_and_the_gap():
    robot = _robot()
    with pytest.raises(UnreachableError, match=r"^ik: plate position out of reach of arm \d by "
                                               r"[0-9.]+ m \(x = "):
        robot.ik([0.0, 0.0, -5.0, 0.0])


def test_the_telescope_coming_apart_is_named_with_its_length():
    # tubes 0.3 + 0.2 m: a plate 0.8 m below the base joint is within the arms' reach only
    robot = _robot(l_shaft_upper=0.3, l_shaft_lower=0.2, h_shaft=0.0)
    x = np.array([0.0, 0.0, -0.8, 0.0])
    with pytest.raises(UnreachableError, match=r"ik: the shaft's telescope would come apart: "
                                               r"the plate centre is L = 0\.8 m .* beyond "
                                               r"l_shaft_upper \+ l_shaft_lower = 0\.5 m"):
        robot.ik(x)
    far = FourAxisDelta(dataclasses.replace(robot.params, l_shaft_upper=1.0))
    q = far.ik(x)
    with pytest.raises(UnreachableError, match=r"mass_matrix: the shaft's telescope"):
        robot.mass_matrix(q, x)
    # a kernel that takes only q finds the plate by the rotary fk to say the same
    with pytest.raises(UnreachableError, match=r"inverse_dynamics: the shaft's telescope would "
                                               r"come apart: the plate centre is L = 0\.8 m"):
        robot.inverse_dynamics(q, np.zeros(4), np.zeros(4))


def test_the_shaft_singularity_is_named():
    # base joint moved to the plate centre of a reachable state: L = 0
    q, x, _, _ = sample_states4(P4, 1, 5)
    robot = _robot(h_shaft=float(x[0, 2]))
    centred = np.array([0.0, 0.0, x[0, 2], x[0, 3]])
    qc = robot.ik(centred)
    with pytest.raises(SingularError, match=r"mass_matrix: the shaft's singularity: the plate "
                                            r"centre is L = 0 m from the shaft's base joint"):
        robot.mass_matrix(qc, centred)
    with pytest.raises(SingularError, match=r"inverse_dynamics: the shaft's singularity"):
        robot.inverse_dynamics(qc, np.zeros(4), np.zeros(4))
    # the kinematics do not use the shaft's direction: mu_4 = L / l_b = 0 there
    assert robot.singularity_measures(qc, centred)[3] == 0.0


def test_psi_that_does_not_match_q4_is_named():
    robot = _robot()
    q, x, _, _ = sample_states4(P4, 2, 7)
    bad = x.copy()
    bad[1, 3] += 0.01
    with pytest.raises(BadInputError, match=r"jacobian at index \(1,\): psi = [-0-9.]+ rad "
                                            r"does not match q4 = [-0-9.]+ rad"):
        robot.jacobian(q, bad)
    moved = x.copy()
    moved[1, 2] += 0.01
    with pytest.raises(BadInputError, match=r"jacobian at index \(1,\): x does not close the "
                                            r"loops"):
        robot.jacobian(q, moved)


def test_non_finite_input_and_missing_regressor():
    robot = _robot()
    with pytest.raises(BadInputError, match=r"ik: non-finite input"):
        robot.ik([0.0, np.nan, -1.0, 0.0])
    with pytest.raises(NotImplementedError, match="delta4_model emits no identification"):
        robot.regressor(np.zeros(4), np.zeros(4), np.zeros(4))


def test_four_axis_delta_refuses_other_parameters_and_modules():
    with pytest.raises(TypeError, match="FourAxisDelta.params = .*must be a FourAxisRobotParams"):
        FourAxisDelta(P4)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"FourAxisDelta.module = 'delta_model': not a "
                                         r"four-axis Delta's kernels"):
        FourAxisDelta(FourAxisRobotParams(*P4), module="delta_model")
    with pytest.raises(RobotDescriptionError, match=r"h_shaft = 50\.0 m: outside the plausible"):
        _robot(h_shaft=50.0)


def test_each_family_class_loads_its_presets_and_refuses_the_others():
    four = FourAxisDelta.from_preset("irb360_like_4axis")
    rotary = Delta.from_preset("irb360_like")
    assert four.params.as_tuple()[:12] == rotary.params.as_tuple()
    linear = LinearDelta.from_preset("seemecnc_rostock_max_v2")
    assert isinstance(linear.params, LinearRobotParams) and linear.params.l_b == 0.2908
    with pytest.raises(RobotDescriptionError, match=r"unknown preset 'irb360_like' among the "
                                                    r"four_axis Deltas \(it is a rotary"):
        FourAxisDelta.from_preset("irb360_like")
    with pytest.raises(RobotDescriptionError, match=r"'irb360_like_4axis' among the linear "
                                                    r"Deltas \(it is a four_axis"):
        LinearDelta.from_preset("irb360_like_4axis")
    assert LINEAR_ROBOTS  # the canonical linear robots are LinearRobotParams
    assert LinearDelta(LinearRobotParams(*LINEAR_ROBOTS[0][1])).params.family == "linear"


def test_from_file_reads_the_four_axis_file(tmp_path):
    body = "\n".join(f"{k} = {v!r}" for k, v in zip(FOUR_AXIS_PARAM_NAMES, P4))
    path = tmp_path / "four.toml"
    path.write_text(f'family = "four_axis"\n[params]\n{body}\n', encoding="utf-8")
    assert FourAxisDelta.from_file(path).params.as_tuple() == P4
    path.write_text(f"[params]\n{body}\n", encoding="utf-8")
    with pytest.raises(RobotDescriptionError, match=r"four\.toml: family = 'rotary' \(absent\)"):
        FourAxisDelta.from_file(path)


def test_four_axis_rotary_masses_in_grams_warn_as_the_rotary_ones_do():
    """The rotary twelve of a four-axis Delta carry the rotary mass rule: the hobby
    Delta's masses in grams on the canonical four-axis robot's shaft warn by name."""
    import warnings
    from deltagen.description.params import ImplausibleParameterWarning, load_preset
    hobby = load_preset("hobby_delta").as_tuple()
    grams = dict(zip(FOUR_AXIS_PARAM_NAMES, hobby + tuple(P4[12:])))
    for name in ("m_plate", "m_payload", "m_forearm", "m_arm", "m_elbow"):
        grams[name] *= 1000.0
    with pytest.warns(ImplausibleParameterWarning, match=r"m_plate \+ 3 .*grams given\?"):
        robot = FourAxisRobotParams(**grams)
    assert robot.m_arm == grams["m_arm"]  # a warning: the robot is still built
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        FourAxisRobotParams(*P4)


def test_four_axis_fields_too_large_for_a_float_are_named():
    values = dict(zip(FOUR_AXIS_PARAM_NAMES, P4), l_shaft_upper=10 ** 400)
    with pytest.raises(RobotDescriptionError, match=r"l_shaft_upper = 10000000\.\.\. "
                                                    r"\(401 digits\): too large for a float \(m\)"):
        FourAxisRobotParams(**values)
