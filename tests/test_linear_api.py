"""The Python layer of the linear Delta: LinearRobotParams, robot files with
``family = "linear"``, and LinearDelta's methods and errors."""

import numpy as np
import pytest

import linear_reference as lref

from conftest import LINEAR_ROBOTS, sample_linear_states
from deltagen.api import BadInputError, SingularError, UnreachableError
from deltagen.linear_api import LinearDelta
from deltagen.description.linear_params import (LINEAR_PARAM_NAMES, LinearRobotParams,
                                                load_any_robot, load_linear_robot)
from deltagen.description.params import RobotDescriptionError, RobotParams, load_robot

P = LINEAR_ROBOTS[1][1]
FIELDS = dict(zip(LINEAR_PARAM_NAMES, P))


def _file(tmp_path, name, top, fields=FIELDS):
    body = "\n".join(f"{k} = {v!r}" for k, v in fields.items())
    path = tmp_path / name
    path.write_text(f"{top}[params]\n{body}\n", encoding="utf-8")
    return path


@pytest.mark.parametrize("field,value,message", [
    ("l_b", -0.3, r"l_b = -0\.3 m: must be >= 1e-15"),
    ("m_carriage", "heavy", r"m_carriage = 'heavy': must be a number \(kg\)"),
    ("r_forearm", 2.0, r"r_forearm = 2\.0 1: must be <= 1\.0"),
    ("l_b", 0.1, r"l_b = 0\.1 m, \|r_a - r_b\| = 0\.16\d* m: must have l_b > \|r_a - r_b\|"),
    ("r_a", 200.0, r"r_a = 200\.0 m: outside the plausible range"),
    ("g", True, r"g = True: must be a number"),
])
def test_linear_params_errors_name_the_field_and_the_value(field, value, message):
    with pytest.raises(RobotDescriptionError, match=message):
        LinearRobotParams(**{**FIELDS, field: value})


def test_linear_params_are_the_nine_fields_in_order_and_frozen():
    robot = LinearRobotParams(**FIELDS)
    assert robot.as_tuple() == P and robot.family == "linear"
    with pytest.raises(AttributeError):
        robot.l_b = 1.0  # type: ignore[misc]


def test_robot_files_say_their_family(tmp_path):
    linear = _file(tmp_path, "rails.toml", 'name = "rails"\nfamily = "linear"\n')
    assert load_linear_robot(linear) == LinearRobotParams(**FIELDS)
    assert load_any_robot(linear) == LinearRobotParams(**FIELDS)
    with pytest.raises(RobotDescriptionError, match=r"rails\.toml: family = 'linear': a linear "
                                                    r"Delta, not a rotary one"):
        load_robot(linear)
    no_family = _file(tmp_path, "plain.toml", "")
    with pytest.raises(RobotDescriptionError, match=r"plain\.toml: family = 'rotary' \(absent\): "
                                                    "not a linear Delta"):
        load_linear_robot(no_family)
    odd = _file(tmp_path, "odd.toml", 'family = "hexapod"\n')
    with pytest.raises(RobotDescriptionError, match=r"odd\.toml: family = 'hexapod': must be one"):
        load_any_robot(odd)
    missing = _file(tmp_path, "short.toml", 'family = "linear"\n',
                    {k: v for k, v in FIELDS.items() if k != "m_carriage"})
    with pytest.raises(RobotDescriptionError, match=r"missing field\(s\) m_carriage"):
        load_linear_robot(missing)
    rotary_fields = _file(tmp_path, "mixed.toml", 'family = "linear"\n',
                          {**FIELDS, "l_a": 0.2})
    with pytest.raises(RobotDescriptionError, match=r"unknown field\(s\) l_a for a linear Delta"):
        load_linear_robot(rotary_fields)


def test_a_rotary_file_still_loads_as_before(tmp_path):
    rl5 = tmp_path / "rl5.toml"
    rl5.write_text('family = "rotary"\n[params]\n' + "\n".join(
        f"{k} = {v!r}" for k, v in zip(
            ("r_a", "r_b", "l_a", "l_b", "m_plate", "m_payload", "m_forearm", "m_arm",
             "m_elbow", "i_motor", "r_forearm", "g"),
            (0.33, 0.125, 0.42, 1.055, 3.594, 0.0, 1.05, 3.696, 0.226, 0.626175, 2 / 3,
             9.81))) + "\n")
    assert isinstance(load_robot(rl5), RobotParams)
    assert isinstance(load_any_robot(rl5), RobotParams)


def test_linear_delta_methods_are_the_kernels_and_raise_named_errors(linear_model):
    robot = LinearDelta(LinearRobotParams(**FIELDS))
    q, x, qd, qdd = sample_linear_states(P, 8, 2)
    np.testing.assert_array_equal(robot.ik(x), linear_model.ik(P, x))
    np.testing.assert_array_equal(robot.mass_matrix(q), linear_model.mass_matrix(P, q, robot.fk(q)))
    tau = robot.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(robot.regressor(q, qd, qdd) @ robot.base_parameters(), tau,
                               rtol=1e-12, atol=1e-12 * np.abs(tau).max())
    assert set(robot.kernel_names()) >= {"ik", "fk", "forward_dynamics", "control_terms"}
    # B_1 = (-0.26, 0) is 0.46 m from rail 1 at (0.2, 0): 0.16 m beyond l_b = 0.3 m
    with pytest.raises(UnreachableError, match=r"ik: plate position out of reach of rail 1 by "
                                               r"0\.16 m"):
        robot.ik([-0.3, 0.0, 0.0])
    with pytest.raises(BadInputError, match="x does not close the loops"):
        robot.jacobian(q[0], x[0] + np.array([0.0, 0.0, 0.01]))
    # x = R - l_b along x: forearm 1 horizontal (a type-1 singularity), rails 2, 3 reach
    at_limit = np.array([0.16 - 0.3, 0.0, 0.0])
    q_limit = np.nan_to_num(lref.ik(P, at_limit))
    with pytest.raises(SingularError, match="jacobian_inverse"):
        robot.jacobian_inverse(q_limit, at_limit)


def test_linear_delta_refuses_rotary_parameters_and_modules():
    with pytest.raises(TypeError, match="must be a LinearRobotParams"):
        LinearDelta(P)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="not a linear Delta's kernels"):
        LinearDelta(LinearRobotParams(**FIELDS), module="delta_model")
