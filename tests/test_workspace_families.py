"""The workspace of the linear and the four-axis Delta (analysis.workspace and
``deltagen workspace``), each against geometry computed here without the kernels."""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest

from deltagen.analysis import workspace
from deltagen.checking.runtime import generated_model
from deltagen.cli.app import main
from deltagen.description.four_axis_params import load_four_axis_robot
from deltagen.description.linear_params import load_linear_preset
from deltagen.description.params import load_preset, preset_path

ROSTOCK = "seemecnc_rostock_max_v2"
#: From the Rostock preset's header (Klipper's configuration): carriages homed at
#: q = 0.612437 m, print radius 115.046 mm, z from 0 to 380 mm.
Q_HOME, PRINT_RADIUS, MAX_Z = 0.612437, 0.115046, 0.380
ARM_ANGLES = np.array([0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0])


def _rail_distances(params, x, y):
    """d_i (3, ...) m: horizontal distance of plate joint B_i from rail i (Rz(phi_i)
    [r_a - r_b, 0] relative to the plate centre)."""
    radius = params.r_a - params.r_b
    return np.stack([np.hypot(x - radius * np.cos(a), y - radius * np.sin(a))
                     for a in ARM_ANGLES])


def _disc_prediction(params, rails, x, y, z):
    """Reachable at height z: every d_i <= l_b and the carriage height z + sqrt(l_b^2 - d_i^2)
    within the rails; also the distance (m, in q) of each point from the nearest bound."""
    d = _rail_distances(params, x, y)
    with np.errstate(invalid="ignore"):
        q = z + np.sqrt(params.l_b ** 2 - d ** 2)
    inside = (d <= params.l_b) & (q >= rails.q_min) & (q <= rails.q_max)
    margin = np.fmin.reduce([np.abs(params.l_b - d), np.abs(q - rails.q_min),
                             np.abs(rails.q_max - q)])     # fmin: NaN (no q) ignored
    return np.all(inside, axis=0), np.min(margin, axis=0)


@pytest.mark.parametrize("z, nonempty", [(0.0, False), (0.05, True), (0.1, True), (0.3, True),
                                         (0.36, True), (0.45, False)])
def test_a_linear_cut_is_the_intersection_of_the_three_rail_discs(linear_model, z, nonempty):
    """Rails 0.25 m to the endstop: low cuts need every carriage >= 0.25 m (a plate joint
    within sqrt(l_b^2 - (0.25 - z)^2) of each rail), high cuts every carriage <= 0.612 m
    (farther than sqrt(l_b^2 - (0.612 - z)^2)); 0 and 0.45 m fall outside both."""
    robot = load_linear_preset(ROSTOCK)
    rails = workspace.RailTravel(0.25, Q_HOME)
    cut = workspace.horizontal_slice(linear_model, robot, z, n=81, rails=rails)
    yy, xx = np.meshgrid(cut.xs, cut.ys, indexing="ij")
    predicted, margin = _disc_prediction(robot, rails, xx, yy, z)
    clear = margin > 1e-6                     # grid points not on a bound (none fell there)
    assert clear.mean() > 0.99
    np.testing.assert_array_equal(cut.reachable[0][clear], predicted[clear])
    assert predicted.any() == nonempty


def test_the_klipper_print_volume_is_reachable_and_its_top_is_the_endstop(linear_model):
    """Klipper's print radius 115.046 mm reaches every rail (174.75 + 115.046 < 290.8 mm),
    so the whole disc is reachable up to z = q_home - l_b; the axis up to 380 mm."""
    robot = load_linear_preset(ROSTOCK)
    rails = workspace.RailTravel(0.0, Q_HOME)
    for z in (0.0, 0.15, Q_HOME - robot.l_b - 1e-4):
        cut = workspace.horizontal_slice(linear_model, robot, z, n=101, rails=rails)
        yy, xx = np.meshgrid(cut.xs, cut.ys, indexing="ij")
        inside = np.hypot(xx, yy) <= PRINT_RADIUS
        assert cut.reachable[0][inside].all(), z
    centre = 50                                # xs[50] = 0 on 101 points
    for z, reachable in ((MAX_Z - 1e-4, True), (MAX_Z + 1e-3, False)):
        cut = workspace.horizontal_slice(linear_model, robot, z, n=101, rails=rails)
        assert cut.xs[centre] == 0.0 and cut.reachable[0][centre, centre] == reachable, z
    assert not cut.edge_is_serial


def test_the_four_axis_workspace_is_the_rotary_one_where_the_shaft_reaches(model, model4):
    rotary = load_preset("irb360_like")
    preset = load_four_axis_robot(preset_path("irb360_like_4axis", "four_axis"))
    grid = workspace.WorkspaceGrid(21, 21)
    ref = workspace.workspace_map(model, rotary, grid)
    for four in (preset, dataclasses.replace(preset, l_shaft_upper=0.5, l_shaft_lower=0.6)):
        wmap = workspace.workspace_map(model4, four, grid)
        zz, yy, xx = np.meshgrid(ref.zs, ref.ys, ref.xs, indexing="ij")
        shaft = np.sqrt(xx ** 2 + yy ** 2 + (zz - four.h_shaft) ** 2)
        reach = shaft <= four.l_shaft_upper + four.l_shaft_lower
        np.testing.assert_array_equal(wmap.reachable, ref.reachable & reach)
        for name in ("serial", "parallel", "inv_cond"):
            np.testing.assert_allclose(getattr(wmap, name)[wmap.reachable],
                                       getattr(ref, name)[wmap.reachable], rtol=1e-12)
    assert (ref.reachable & ~reach).sum() > 50     # the short shaft cuts the workspace


def test_workspace_refuses_a_model_of_another_family_and_a_missing_rail_travel(model, model4,
                                                                              linear_model):
    linear = load_linear_preset(ROSTOCK)
    with pytest.raises(ValueError, match=r"model delta_model is a rotary Delta's, the "
                                         r"parameters a linear Delta's"):
        workspace.workspace_map(model, linear, rails=workspace.RailTravel(0.0, 1.0))
    with pytest.raises(ValueError, match=r"rails' travel \(q_min, q_max\) is needed"):
        workspace.horizontal_slice(linear_model, linear, 0.1)
    with pytest.raises(ValueError, match=r"rail travel is for linear Deltas only, this is a "
                                         r"four_axis Delta"):
        workspace.horizontal_slice(model4, load_four_axis_robot(
            preset_path("irb360_like_4axis", "four_axis")), -1.0,
            rails=workspace.RailTravel(0.0, 1.0))
    with pytest.raises(ValueError, match=r"RailTravel: q_min = 1\.0 m, q_max = 0\.5 m"):
        workspace.RailTravel(1.0, 0.5)
    with pytest.raises(ValueError, match=r"RailTravel.q_max = nan: must be a finite"):
        workspace.RailTravel(0.0, float("nan"))


def test_the_command_reads_the_family_and_says_what_it_did(capsys, tmp_path):
    assert main(["workspace", "--preset", ROSTOCK, "--rails", f"0.0,{Q_HOME}", "--grid", "9",
                 "--out", str(tmp_path)]) == 0
    assert "linear Delta" in capsys.readouterr().out
    assert main(["workspace", "--preset", "irb360_like_4axis", "--grid", "9",
                 "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "psi = q4 is free at every X" in out and "volume_m3" in out
    assert {p.name for p in tmp_path.iterdir()} == {
        f"{name}_workspace_{kind}.png" for name in (ROSTOCK, "irb360_like_4axis")
        for kind in ("slice", "3d")}


@pytest.mark.parametrize("args, message", [
    (["--preset", ROSTOCK], r"--rails Q_MIN,Q_MAX is required for a linear Delta"),
    (["--preset", ROSTOCK, "--rails", "0.1"], r"--rails = '0\.1': must be two numbers"),
    (["--preset", ROSTOCK, "--rails", "a,b"], r"--rails = 'a,b': must be two numbers"),
    (["--preset", ROSTOCK, "--rails", "0.5,0.1"], r"--rails = '0\.5,0\.1': RailTravel: q_min"),
    (["--preset", "irb360_like", "--rails", "0,1"],
     r"--rails = '0,1': the rails' travel is for linear Deltas only; this robot is a rotary"),
    (["--preset", "no_such_robot"], r"unknown preset 'no_such_robot'"),
])
def test_the_command_refuses_what_it_cannot_do(capsys, tmp_path, args, message):
    assert main(["workspace", "--grid", "5", "--out", str(tmp_path), *args]) == 2
    err = capsys.readouterr().err
    assert re.search(message, err) and "Traceback" not in err, err
    assert not list(tmp_path.iterdir())
