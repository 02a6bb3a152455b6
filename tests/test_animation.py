"""``deltagen figure animation``: the GIF of the pick-and-place cycle."""

from __future__ import annotations

import numpy as np
from conftest import ROOT, ROBOTS, sample_states
from PIL import Image

from deltagen.analysis.animation import robot_points
from deltagen.cli.app import main
from deltagen.description.params import RobotParams


COMMITTED = ROOT / "docs" / "figures" / "pick_and_place_autonox_rl5.gif"


def test_drawn_robot_has_the_robots_lengths(model):
    """Arms l_a from the motors, forearms l_b from elbow to plate joint, on random robots."""
    for name, p in ROBOTS:
        robot = RobotParams(*p)
        q, x, _, _ = sample_states(model, p, 20, 3)
        for qk, xk in zip(q, x):
            pts = robot_points(robot, qk, xk)
            np.testing.assert_allclose(np.linalg.norm(pts["elbows"] - pts["motors"], axis=-1),
                                       robot.l_a, rtol=1e-12, err_msg=name)
            np.testing.assert_allclose(np.linalg.norm(pts["elbows"] - pts["joints"], axis=-1),
                                       robot.l_b, rtol=1e-9, err_msg=name)


def test_the_command_writes_a_gif_and_refuses_other_paths(tmp_path, capsys, monkeypatch):
    import deltagen.analysis.animation as animation

    real = animation.cycle_animation
    monkeypatch.setattr(animation, "cycle_animation",
                        lambda robot, name, out: real(robot, name, out, frames=2))
    assert main(["figure", "animation", "--out", str(tmp_path)]) == 0
    with Image.open(tmp_path / "pick_and_place_autonox_rl5.gif") as gif:
        assert gif.format == "GIF" and gif.n_frames == 2
    capsys.readouterr()
    for out, why in ((tmp_path / "a.png", "must be a file ending in .gif or an existing directory"),
                     (tmp_path / "new" / "a.gif", "does not exist (deltagen creates none")):
        assert main(["figure", "animation", "--out", str(out)]) == 2
        assert why in capsys.readouterr().err and not out.exists()


def test_the_committed_gif_is_small_and_animated():
    assert COMMITTED.stat().st_size < 2_000_000
    with Image.open(COMMITTED) as gif:
        assert gif.n_frames >= 24 and gif.info["duration"] > 0
