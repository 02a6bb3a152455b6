"""A Klipper configuration, converted, is a linear Delta whose kinematics are Klipper's.

Klipper's formulas (tests/klipper_reference.py, in Klipper's frame and
millimetres) against the generated ``delta_linear_model`` (the model's frame,
metres) through import-klipper's mapping: X = Rz(-theta_A) X_klipper / 1000
and q_i = s_i / 1000 (chain i = tower A, B, C), with no offset between
Klipper's stepper positions and q.  Robots: the Rostock preset's configuration
and seeded random configurations (delta_radius, arm, tower rotation,
position_endstop); states: seeded toolhead positions over Klipper's print area,
its rim included.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import klipper_reference as kref
from conftest import ROOT, load_numpy_model
from deltagen.description.klipper_file import LINEAR_PARAM_NAMES, import_klipper
from deltagen.description.params import tomllib

LINEAR_MODEL = ROOT / "generated" / "python" / "delta_linear_model.py"
ROSTOCK = ROOT / "tests" / "data" / "klipper" / "seemecnc_rostock_max_v2.cfg"
N_CONFIGS = 12
N_STATES = 4000
#: Worst differences allowed, relative to l_b: measured ik 4.2e-15, fk 1.2e-15 (the rim
#: of the print area, where a carriage moves 12 times as fast as the toolhead, included).
IK_TOL = 1e-13
FK_TOL = 1e-13


@pytest.fixture(scope="module")
def linear():
    assert LINEAR_MODEL.is_file(), f"{LINEAR_MODEL} is not emitted (deltagen generate)"
    return load_numpy_model(LINEAR_MODEL, "delta_linear_model")


def random_config(rng) -> str:
    radius = rng.uniform(60.0, 220.0)
    arm = radius * rng.uniform(1.4, 2.4)
    turn = rng.uniform(-180.0, 180.0)
    angles = "".join(f"[stepper_{t}]\nangle: {a + turn!r}\n"
                     for t, a in zip("abc", kref.DEFAULT_ANGLES_DEG))
    return (f"[printer]\nkinematics: delta\ndelta_radius: {radius!r}\n"
            f"[stepper_a]\narm_length: {arm!r}\nposition_endstop: {rng.uniform(150, 600)!r}\n"
            + angles)


def configs(tmp_path):
    """(robot-file text's p, TowerMap, KlipperDelta) of the Rostock and N_CONFIGS seeded ones."""
    rng = np.random.default_rng(20261216)
    paths = [ROSTOCK]
    for k in range(N_CONFIGS):
        paths.append(tmp_path / f"random{k}.cfg")
        paths[-1].write_text(random_config(rng), encoding="utf-8")
    out = []
    for path in paths:
        result = import_klipper(path)
        params = tomllib.loads(result.text)["params"]
        out.append((tuple(params[n] for n in LINEAR_PARAM_NAMES), result.tmap, result.delta))
    return out


def toolhead_states(delta, rng, n=N_STATES) -> np.ndarray:
    """Seeded toolhead positions (n, 3) mm: the print area (half on its rim), z 0 to 400."""
    r = delta.build_radius() * np.where(np.arange(n) % 2, 1.0, np.sqrt(rng.uniform(0, 1, n)))
    a = rng.uniform(0.0, 2.0 * math.pi, n)
    return np.stack([r * np.cos(a), r * np.sin(a), rng.uniform(0.0, 400.0, n)], axis=-1)


def test_converted_ik_and_fk_are_klippers(linear, tmp_path):
    """ik of the converted robot at the mapped toolhead position is Klipper's stepper
    positions / 1000; fk of those is the mapped toolhead, and so is the mapped
    result of Klipper's own trilateration (within IK_TOL, FK_TOL times l_b)."""
    rng = np.random.default_rng(7)
    worst_ik = worst_fk = 0.0
    for p, tmap, delta in configs(tmp_path):
        xyz = toolhead_states(delta, rng)
        s = kref.stepper_positions(delta.towers_mm(), delta.arm_lengths, xyz)
        assert np.all(np.isfinite(s))
        q = linear.ik(p, tmap.model_position(xyz))
        ik_err = np.max(np.abs(q - tmap.model_q(s))) / p[2]
        x = linear.fk(p, tmap.model_q(s))
        fk_err = np.max(np.abs(x - tmap.model_position(xyz))) / p[2]
        tri = kref.toolhead_position(delta.towers_mm(), delta.arm_lengths, s)
        tri_err = np.max(np.abs(x - tmap.model_position(tri))) / p[2]
        assert ik_err < IK_TOL and fk_err < FK_TOL and tri_err < FK_TOL, (tmap, ik_err, fk_err)
        worst_ik, worst_fk = max(worst_ik, ik_err), max(worst_fk, fk_err, tri_err)
    print(f"worst relative to l_b: ik {worst_ik:.2e}, fk {worst_fk:.2e}")


def test_a_wrong_mapping_is_caught(linear, tmp_path):
    """The comparison tells mappings apart: the frame not turned, chains 2 and 3
    swapped, or q offset by 1 mm, each misses Klipper's by far more than IK_TOL."""
    p, tmap, delta = configs(tmp_path)[0]
    xyz = toolhead_states(delta, np.random.default_rng(8), 200)
    s = kref.stepper_positions(delta.towers_mm(), delta.arm_lengths, xyz)
    unturned = dataclasses.replace(tmap, rotation_deg=0.0)
    swapped = dataclasses.replace(tmap, chains=(0, 2, 1))
    for wrong, offset in ((unturned, 0.0), (swapped, 0.0), (tmap, 1.0)):
        q = linear.ik(p, wrong.model_position(xyz))
        assert np.max(np.abs(q - wrong.model_q(s + offset))) / p[2] > 1e-4


def test_homed_carriages(linear):
    """At the endstops Klipper's toolhead is at (0, 0, position_endstop) and its carriages at
    position_endstop + sqrt(L^2 - R^2): fk of the q the preset states as homed is there."""
    result = import_klipper(ROSTOCK)
    p = tuple(tomllib.loads(result.text)["params"][n] for n in LINEAR_PARAM_NAMES)
    line = next(ln for ln in result.text.splitlines() if ln.startswith("# Homed"))
    q_home = [float(v) for v in line.split("q = ")[1].rstrip(" m.").split(", ")]
    d = result.delta
    expect = [(e + math.sqrt(L ** 2 - d.delta_radius ** 2)) / 1000.0
              for e, L in zip(d.position_endstops, d.arm_lengths)]
    np.testing.assert_allclose(q_home, expect, rtol=1e-6)
    x = linear.fk(p, np.array(expect))
    np.testing.assert_allclose(x, result.tmap.model_position([0.0, 0.0, 380.0]), atol=1e-12)


def test_only_the_radius_difference_matters(linear, tmp_path):
    """The file's r_b = 0 is no assumption: raising r_a and r_b together changes no
    kernel output (kinematics, mass matrix, gravity, dynamics) beyond rounding."""
    p, tmap, delta = configs(tmp_path)[0]
    rng = np.random.default_rng(9)
    x = tmap.model_position(toolhead_states(delta, rng, 500))
    shifted = (p[0] + 0.045, p[1] + 0.045) + p[2:]
    qd = rng.normal(0.0, 0.2, x.shape)
    qdd = rng.normal(0.0, 2.0, x.shape)
    q = linear.ik(p, x)
    for name, args in (("ik", (x,)), ("fk", (q,)), ("mass_matrix", (q, x)), ("gravity", (q, x)),
                       ("jacobian", (q, x)), ("inverse_dynamics", (q, qd, qdd))):
        a, b = getattr(linear, name)(p, *args), getattr(linear, name)(shifted, *args)
        assert np.all(np.isfinite(a))
        np.testing.assert_allclose(b, a, rtol=1e-11, atol=1e-11 * np.max(np.abs(a)),
                                   err_msg=name)


def test_the_preset_file_through_the_python_layer(tmp_path):
    """The user's path: LinearDelta.from_file of the preset robot file gives Klipper's
    stepper positions for a toolhead position and back, and a toolhead outside the
    arms' reach gets the layer's error, not a number."""
    from deltagen.linear_api import LinearDelta

    robot = LinearDelta.from_file(ROOT / "robots" / "seemecnc_rostock_max_v2.toml")
    tmap = import_klipper(ROSTOCK).tmap
    d = import_klipper(ROSTOCK).delta
    xyz = np.array([30.0, -45.0, 120.0])
    s = kref.stepper_positions(d.towers_mm(), d.arm_lengths, xyz)
    np.testing.assert_allclose(robot.ik(tmap.model_position(xyz)), tmap.model_q(s), atol=1e-15)
    np.testing.assert_allclose(robot.fk(tmap.model_q(s)), tmap.model_position(xyz), atol=1e-15)
    with pytest.raises(ValueError, match="out of reach of rail"):
        robot.ik(tmap.model_position([600.0, 0.0, 100.0]))
