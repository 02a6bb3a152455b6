"""The four-axis preset robots/irb360_like_4axis.toml and FourAxisRobotParams."""

from __future__ import annotations

import numpy as np
import pytest

from conftest import sample_states4
from deltagen.description.four_axis_params import (FOUR_AXIS_PARAM_NAMES, FourAxisRobotParams,
                                       load_four_axis_robot)
from deltagen.description.params import PRESETS_DIR, RobotDescriptionError, load_robot

PRESET = PRESETS_DIR / "irb360_like_4axis.toml"
#: Fields with no published value for this geometry: each must be marked ASSUMED.
ASSUMED_FIELDS = ("m_plate", "m_forearm", "m_arm", "m_elbow", "i_motor", "i_motor4",
                  "i_tool", "m_shaft_upper", "l_shaft_upper", "m_shaft_lower",
                  "l_shaft_lower", "h_shaft")


def test_preset_is_the_rotary_preset_plus_the_fourth_axis():
    robot = load_four_axis_robot(PRESET)
    assert robot.as_tuple()[:12] == load_robot(PRESETS_DIR / "irb360_like.toml").as_tuple()
    lines = {line.split("=")[0].strip(): line for line in PRESET.read_text().splitlines()
             if "=" in line and not line.startswith("#")}
    unmarked = [f for f in ASSUMED_FIELDS if "ASSUMED" not in lines[f]]
    assert not unmarked, f"not marked ASSUMED: {unmarked}"


def test_preset_telescope_reaches_the_working_range(model4):
    p4 = load_four_axis_robot(PRESET).as_tuple()
    q, x, qd, qdd = sample_states4(p4, 400, 7)
    reach = np.linalg.norm(x[:, :3] - np.array([0.0, 0.0, p4[18]]), axis=1)
    assert reach.max() < p4[15] + p4[17]
    _, status = model4.inverse_dynamics_with_status(p4, q, qd, qdd)
    assert np.all(status == 0)


def test_errors_name_the_field_and_value(tmp_path):
    values = dict(zip(FOUR_AXIS_PARAM_NAMES, load_four_axis_robot(PRESET).as_tuple()))
    with pytest.raises(RobotDescriptionError, match=r"l_shaft_lower = -0\.2 m"):
        FourAxisRobotParams(**{**values, "l_shaft_lower": -0.2})
    with pytest.raises(RobotDescriptionError, match=r"i_motor4 and i_tool are both 0"):
        FourAxisRobotParams(**{**values, "i_motor4": 0.0, "i_tool": 0.0})
    with pytest.raises(RobotDescriptionError, match=r"unknown field\(s\) l_shaft"):
        FourAxisRobotParams.from_mapping({**values, "l_shaft": 1.0})
    with pytest.raises(RobotDescriptionError, match="load_four_axis_robot"):
        load_robot(PRESET)
    rotary = tmp_path / "rotary.toml"
    rotary.write_text((PRESETS_DIR / "irb360_like.toml").read_text())
    with pytest.raises(RobotDescriptionError, match=r"family = 'rotary' \(absent\)"):
        load_four_axis_robot(rotary)


def test_any_family_loader_reads_the_four_axis_file():
    from deltagen.description.linear_params import load_any_robot
    robot = load_any_robot(PRESET)
    assert isinstance(robot, FourAxisRobotParams)
    assert robot.as_tuple() == load_four_axis_robot(PRESET).as_tuple()
