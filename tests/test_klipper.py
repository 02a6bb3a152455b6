"""deltagen import-klipper: Klipper's configuration rules, the tower mapping, the robot file.

The kinematics through the mapping (Klipper's formulas against the generated
linear Delta) are in test_klipper_kinematics.py.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import klipper_reference as kref
from deltagen.description import klipper
from deltagen.description.klipper_cfg import (SAVE_CONFIG_HEADER, KlipperConfigError,
                                              read_config)
from deltagen.description.klipper_file import (ASSUMED_MASSES, LINEAR_PARAM_NAMES,
                                               import_klipper, parse_masses)
from deltagen.description.linear_params import load_linear_preset
from deltagen.description.params import RobotDescriptionError, load_preset, tomllib

from conftest import ROOT

DATA = ROOT / "tests" / "data" / "klipper"
ROSTOCK = DATA / "seemecnc_rostock_max_v2.cfg"
PRESET = ROOT / "robots" / "seemecnc_rostock_max_v2.toml"

BASE = """\
[printer]
kinematics: delta
delta_radius: 140.0

[stepper_a]
position_endstop: 300
arm_length: 250.0

[stepper_b]
[stepper_c]
"""


def write(tmp_path, text, name="printer.cfg"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def delta_of(tmp_path, text):
    return klipper.load_klipper_delta(write(tmp_path, text))


def saved(block: str) -> str:
    """A SAVE_CONFIG block as Klipper writes it, holding the config text ``block``."""
    body = "\n".join(("#*# " + line).rstrip() for line in block.strip().split("\n"))
    return SAVE_CONFIG_HEADER + body + "\n"


# ------------------------------------------------------------------ reading
def test_defaults_of_klipper():
    """arm_length and position_endstop of B and C default to A's, angles to 210/330/90,
    print_radius to delta_radius."""
    d = klipper.klipper_delta(read_config(ROSTOCK))
    assert d.delta_radius == 174.75 and d.print_radius == 174.75
    assert d.arm_lengths == (290.8, 290.8, 290.8)
    assert d.angles == (210.0, 330.0, 90.0)
    assert d.position_endstops == (380.0, 380.0, 380.0)
    assert d.rotation_distances == (40.0, 40.0, 40.0)


def test_comments_separators_and_continuations(tmp_path):
    text = BASE.replace("delta_radius: 140.0", "Delta_Radius = 141.5   ; calibrated\n"
                        "# delta_radius: 999\nprint_radius: 120 # inline").replace(
        "[stepper_b]", "[stepper_b]\nangle: 330.5#no space needed for '#'\nnotes: first\n  second")
    d = delta_of(tmp_path, text)
    assert d.delta_radius == 141.5 and d.print_radius == 120.0 and d.angles[1] == 330.5
    assert read_config(tmp_path / "printer.cfg")["stepper_b"]["notes"].text == "first\nsecond"


def test_later_values_and_includes_in_order(tmp_path):
    """An include is read where it stands: values after it override it, it overrides
    those before; a glob includes in sorted order; paths are relative to the includer."""
    (tmp_path / "parts").mkdir()
    write(tmp_path / "parts", "[printer]\ndelta_radius: 150\n", "a.cfg")
    write(tmp_path / "parts", "[printer]\ndelta_radius: 160\n[stepper_b]\narm_length: 251\n",
          "b.cfg")
    write(tmp_path / "parts", "[include ../more/c.cfg]\n", "z.cfg")
    (tmp_path / "more").mkdir()
    write(tmp_path / "more", "[stepper_c]\nangle: 91\n", "c.cfg")
    d = delta_of(tmp_path, BASE + "[include parts/*.cfg]\n")
    assert d.delta_radius == 160.0 and d.arm_lengths[1] == 251.0 and d.angles[2] == 91.0
    d = delta_of(tmp_path, "[include parts/*.cfg]\n" + BASE)
    assert d.delta_radius == 140.0, "the main file's later value wins"
    sections = read_config(tmp_path / "printer.cfg")
    assert sections["stepper_b"]["arm_length"].origin.endswith("b.cfg")
    assert delta_of(tmp_path, BASE + "[include nothing/*.cfg]\n").delta_radius == 140.0


def test_bad_includes(tmp_path):
    with pytest.raises(KlipperConfigError, match=r"\[include missing.cfg\]: file .*missing.cfg "
                       "does not exist"):
        delta_of(tmp_path, BASE + "[include missing.cfg]\n")
    write(tmp_path, "[include loop_b.cfg]\n", "loop_a.cfg")
    write(tmp_path, "[include loop_a.cfg]\n", "loop_b.cfg")
    with pytest.raises(KlipperConfigError, match="recursive include of .*loop_a.cfg"):
        delta_of(tmp_path, BASE + "[include loop_a.cfg]\n")


def test_save_config_overrides_the_rest(tmp_path):
    """What DELTA_CALIBRATE's SAVE_CONFIG writes wins over the main file and its includes,
    and the robot file names where those values came from."""
    write(tmp_path, "[stepper_a]\narm_length: 252\n", "inc.cfg")
    block = saved("[printer]\ndelta_radius = 139.25\n\n[stepper_a]\nangle = 210.000000\n"
                  "arm_length = 250.500000\n[stepper_b]\narm_length = 250.500000\n"
                  "[stepper_c]\narm_length = 250.500000\n")
    path = write(tmp_path, BASE + "[include inc.cfg]\n" + block)
    d = klipper.load_klipper_delta(path)
    assert d.delta_radius == 139.25 and d.arm_lengths == (250.5, 250.5, 250.5)
    text = import_klipper(path).text
    assert "#   [printer] delta_radius from the SAVE_CONFIG block (calibrated)" in text
    assert tomllib.loads(text)["params"]["r_a"] == 0.13925


@pytest.mark.parametrize("damage, match", [
    (lambda t, b: t.replace("[stepper_b]", "#*# [stepper_b]") + b, "line 9: a '#\\*# ' line outside"),
    (lambda t, b: t + b + "[stepper_c]\nangle: 90\n", "line 17: '\\[stepper_c\\]' after the "
     "SAVE_CONFIG header"),
    (lambda t, b: t + b + b, "two SAVE_CONFIG headers"),
])
def test_damaged_save_config_is_refused(tmp_path, damage, match):
    """Klipper silently ignores a damaged block (the printer then runs uncalibrated):
    refused here, with the line."""
    block = saved("[printer]\ndelta_radius = 139.25")
    with pytest.raises(KlipperConfigError, match=match):
        delta_of(tmp_path, damage(BASE, block))


@pytest.mark.parametrize("edit, match", [
    (("kinematics: delta", "kinematics: corexy"), r"\[printer\] kinematics = 'corexy' "
     r"\(.*printer.cfg\): import-klipper reads linear deltas"),
    (("kinematics: delta", "kinematics: rotary_delta"), "rotary Delta"),
    (("delta_radius: 140.0", ""), r"\[printer\] delta_radius: missing"),
    (("delta_radius: 140.0", "delta_radius: -1"), r"delta_radius = -1 mm .*must be above 0"),
    (("delta_radius: 140.0", "delta_radius: nan"), r"delta_radius = 'nan' .*finite number"),
    (("arm_length: 250.0", "arm_length: 140"), r"\[stepper_a\] arm_length = 140 mm .*above 140"),
    (("arm_length: 250.0", "arm_length: 25O"), r"\[stepper_a\] arm_length = '25O' .*number \(mm\)"),
    (("[stepper_b]", "[stepper_b]\nangle: east"), r"\[stepper_b\] angle = 'east' .*\(deg\)"),
    (("[stepper_c]", ""), r"no \[stepper_c\] section"),
    (("delta_radius: 140.0", "delta_radius: 140\ndelta_arm_length: 250"),
     r"\[printer\] delta_arm_length = 250 .*\[stepper_a\] arm_length"),
    (("[stepper_b]", "[stepper_b]\nrotation_distance: 40\ngear_ratio: 5:0"),
     r"\[stepper_b\] gear_ratio = '5:0'"),
    (("[printer]", "[printer\n"), "not a Klipper configuration"),
    (("delta_radius: 140.0", "delta_radius: 140\nminimum_z_position: 300"),
     r"\[printer\] minimum_z_position = 300 mm: must be below the lowest position_endstop"),
])
def test_errors_name_option_and_value(tmp_path, edit, match):
    with pytest.raises(KlipperConfigError, match=match):
        delta_of(tmp_path, BASE.replace(*edit))


def test_not_a_file(tmp_path):
    with pytest.raises(KlipperConfigError, match="cannot read Klipper configuration"):
        klipper.load_klipper_delta(tmp_path / "none.cfg")
    (tmp_path / "bin.cfg").write_bytes(b"\xff\xfe[printer]")
    with pytest.raises(KlipperConfigError, match="not UTF-8"):
        klipper.load_klipper_delta(tmp_path / "bin.cfg")


# ------------------------------------------------------------------ mapping
@pytest.mark.parametrize("angles, chains, rotation", [
    ((210, 330, 90), (0, 1, 2), 210.0),
    ((0, 120, 240), (0, 1, 2), 0.0),
    ((-30, 90, 210), (0, 1, 2), 330.0),
])
def test_towers_to_chains(tmp_path, angles, chains, rotation):
    """Chain 1 is tower A, chains 2 and 3 the towers 120 and 240 deg counter-clockwise
    from it; the model's +x points at A."""
    text = BASE + "".join(f"[stepper_{t}]\nangle: {a}\n" for t, a in zip("abc", angles))
    tmap = klipper.tower_map(delta_of(tmp_path, text))
    assert tmap.chains == chains and tmap.rotation_deg == rotation and tmap.exact


def test_mapping_puts_each_tower_on_its_chain(tmp_path):
    """Klipper's tower k, mapped into the model's frame, stands at Rz(phi_i)[R, 0]
    for its chain i (phi_i = 0, 120, 240 deg); stepper and q orders invert each other."""
    for angles in ((210, 330, 90), (17, 137, 257), (-100, 20, 140)):
        text = BASE + "".join(f"[stepper_{t}]\nangle: {a}\n" for t, a in zip("abc", angles))
        d = delta_of(tmp_path, text)
        tmap = klipper.tower_map(d)
        t = np.c_[d.towers_mm(), np.zeros(3)]
        for i, k in enumerate(tmap.chains):
            phi = math.radians(120.0 * i)
            expect = 0.140 * np.array([math.cos(phi), math.sin(phi), 0.0])
            np.testing.assert_allclose(tmap.model_position(t[k]), expect, atol=1e-15)
        s = np.array([301.0, 302.0, 303.0])
        np.testing.assert_array_equal(tmap.klipper_steppers(tmap.model_q(s)), s)
        np.testing.assert_array_equal(tmap.model_q(s)[0], s[0] / 1000.0)
        x = np.array([12.5, -40.0, 7.0])
        np.testing.assert_allclose(tmap.klipper_position(tmap.model_position(x)), x, rtol=1e-15)


def test_clockwise_towers_are_refused(tmp_path):
    """Towers A, B, C clockwise: Klipper's own trilateration (klipper_reference) then
    puts the toolhead above the carriages, so no printer runs such a file."""
    angles = (90, 330, 210)
    text = BASE + "".join(f"[stepper_{t}]\nangle: {a}\n" for t, a in zip("abc", angles))
    with pytest.raises(KlipperConfigError, match=r"\[stepper_b\] angle = 330 deg, \[stepper_c\] "
                       "angle = 210 deg: towers A, B, C run clockwise"):
        klipper.tower_map(delta_of(tmp_path, text))
    t = kref.towers(140.0, angles)
    xyz = np.array([10.0, -20.0, 50.0])
    s = kref.stepper_positions(t, [250.0] * 3, xyz)
    found = kref.toolhead_position(t, [250.0] * 3, s)
    assert found[2] > s.max(), "Klipper's root lies above the carriages"
    ccw = kref.toolhead_position(t[[0, 2, 1]], [250.0] * 3, s[[0, 2, 1]])
    np.testing.assert_allclose(ccw, xyz, atol=1e-9)


CALIBRATED = BASE + "[stepper_a]\nangle: 210.35\n[stepper_b]\nangle: 329.8\narm_length: 250.6\n"


def test_asymmetric_towers_are_refused_with_the_option(tmp_path):
    with pytest.raises(KlipperConfigError, match=r"\[stepper_a\] angle = 210.35 deg: the towers "
                       r"are not symmetric .*--symmetrize .* toolhead by up to \d\.\d+ mm"):
        klipper.tower_map(delta_of(tmp_path, CALIBRATED))
    arms_only = BASE + "[stepper_c]\narm_length: 250.3\n"
    with pytest.raises(KlipperConfigError, match=r"\[stepper_c\] arm_length = 250.3 mm"):
        klipper.tower_map(delta_of(tmp_path, arms_only))


def test_symmetrize_reports_its_error(tmp_path):
    """--symmetrize: symmetric towers at the circular mean, the mean arm.  The errors
    it states are the worst toolhead-position and carriage-height differences to
    Klipper's own towers: checked on 20000 seeded points of the print area (half
    on its rim, where the arms are steepest) with Klipper's formulas, both maxima
    within 3 % (measured: 1.009 and 4.032 mm stated, 1.009 and 4.035 sampled)."""
    d = delta_of(tmp_path, CALIBRATED)
    tmap = klipper.tower_map(d, symmetrize=True)
    mean = np.degrees(np.angle(np.mean(np.exp(1j * np.radians(
        np.array(d.angles) - [0, 120, 240])))))
    assert tmap.rotation_deg == pytest.approx(mean % 360, abs=1e-12)
    assert tmap.arm_length == pytest.approx(np.mean(d.arm_lengths), abs=1e-12)
    rng = np.random.default_rng(5)
    n = 20000
    r = d.build_radius() * np.where(np.arange(n) % 2, 1.0, np.sqrt(rng.uniform(0, 1, n)))
    a = rng.uniform(0, 2 * np.pi, n)
    xyz = np.stack([r * np.cos(a), r * np.sin(a), rng.uniform(0, 200, n)], axis=-1)
    s = kref.stepper_positions(d.towers_mm(), d.arm_lengths, xyz)
    sym = kref.towers(d.delta_radius, tmap.rotation_deg + np.array([0.0, 120.0, 240.0]))
    order = list(tmap.chains)
    s_sym = kref.stepper_positions(sym, [tmap.arm_length] * 3, xyz)
    height = float(np.max(np.abs(s[..., order] - s_sym)))
    moved = kref.toolhead_position(sym, [tmap.arm_length] * 3, s[..., order])
    position = float(np.max(np.linalg.norm(moved - xyz, axis=-1)))
    print(f"stated {tmap.worst_position_error_mm:.4g} / {tmap.worst_height_error_mm:.4g} mm, "
          f"sampled {position:.4g} / {height:.4g} mm")
    assert tmap.worst_height_error_mm == pytest.approx(height, rel=0.03)
    assert tmap.worst_position_error_mm == pytest.approx(position, rel=0.03)
    assert 0.3 < position < 3.0
    text = import_klipper(write(tmp_path, CALIBRATED), symmetrize=True).text
    assert f"toolhead by up to\n# {tmap.worst_position_error_mm:.3g} mm" in text


@pytest.mark.parametrize("edit, match", [
    ("[stepper_b]\nangle: 325\n", r"\[stepper_b\] angle = 325 deg: .* more than 2 deg"),
    ("[stepper_c]\narm_length: 256\n", r"\[stepper_c\] arm_length = 256 mm: .* more than 1 %"),
])
def test_gross_deviations_are_refused_even_symmetrized(tmp_path, edit, match):
    with pytest.raises(KlipperConfigError, match=match):
        klipper.tower_map(delta_of(tmp_path, BASE + edit), symmetrize=True)


# ------------------------------------------------------------------ robot file
def test_robot_file_layout_and_assumed_masses():
    text = import_klipper(ROSTOCK).text
    data = tomllib.loads(text)
    assert data["family"] == "linear" and set(data) == {"family", "name", "params"}
    assert tuple(data["params"]) == LINEAR_PARAM_NAMES
    p = data["params"]
    assert (p["r_a"], p["r_b"], p["l_b"]) == (0.17475, 0.0, 0.2908)
    for name in ("m_plate", "m_forearm", "m_carriage"):
        assert p[name] == getattr(ASSUMED_MASSES, name)
        assert any(line.startswith(f"{name} = ") and line.endswith("# kg, ASSUMED")
                   for line in text.splitlines())
    masses, given = parse_masses("m_plate=0.21,m_carriage=0.12")
    text = import_klipper(ROSTOCK, masses=masses, given=given).text
    p = tomllib.loads(text)["params"]
    assert (p["m_plate"], p["m_carriage"], p["m_forearm"]) == (0.21, 0.12, ASSUMED_MASSES.m_forearm)
    assert "m_plate = 0.21" in text and "m_forearm, below are" not in text
    assert [ln for ln in text.splitlines() if "ASSUMED" in ln and "=" in ln] == [
        ln for ln in text.splitlines() if ln.startswith("m_forearm")]


def test_robot_file_states_klippers_print_volume():
    """Klipper's build radius for the Rostock: print_radius 174.75 capped by
    L - R = 116.05 and by the 12:1 tower speed, 12 L / sqrt(145) - R = 115.046 mm
    (Klipper's own formula adds half a step, 0.006 mm at 40 mm per 3200 microsteps)."""
    d = klipper.load_klipper_delta(ROSTOCK)
    assert d.build_radius() == pytest.approx(12 * 290.8 / math.sqrt(145) - 174.75, abs=1e-12)
    assert "radius 115.046 mm about the axis, z from\n# 0 to 380 mm" in import_klipper(ROSTOCK).text


def test_robot_file_is_deterministic_and_folder_free(tmp_path):
    other = tmp_path / "elsewhere"
    other.mkdir()
    copy = other / ROSTOCK.name
    copy.write_bytes(ROSTOCK.read_bytes())
    assert import_klipper(ROSTOCK).text == import_klipper(copy).text
    assert str(tmp_path) not in import_klipper(copy).text


def test_preset_is_the_converter_output():
    """robots/seemecnc_rostock_max_v2.toml is what import-klipper makes of the
    configuration in tests/data/klipper, byte for byte, and loads as a linear preset
    (and is refused, by family, as a rotary one)."""
    name = tomllib.loads(PRESET.read_text(encoding="utf-8"))["name"]
    assert import_klipper(ROSTOCK, name=name).text == PRESET.read_text(encoding="utf-8")
    robot = load_linear_preset(PRESET.stem)
    assert (robot.r_a, robot.l_b) == (0.17475, 0.2908)
    with pytest.raises(RobotDescriptionError, match="among the rotary Deltas .it is a linear"):
        load_preset(PRESET.stem)


@pytest.mark.parametrize("text, match", [
    ("m_plate=0.2,m_plate=0.3", "m_plate given twice"),
    ("m_arm=1", "unknown field 'm_arm'"),
    ("m_plate=-1", r"m_plate = -1.0 kg must be finite and >= 0"),
    ("r_forearm=2", r"r_forearm = 2.0 1 must be in \[0, 1\]"),
    ("m_plate=heavy", "m_plate = 'heavy' is not a number"),
    ("", "empty"),
])
def test_bad_masses(text, match):
    with pytest.raises(ValueError, match=match):
        parse_masses(text)


# ------------------------------------------------------------------ command line
def run(*args, cwd):
    return subprocess.run([sys.executable, "-m", "deltagen", "import-klipper", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd)


def test_command_writes_the_file_and_says_what_is_assumed(tmp_path):
    res = run(ROSTOCK, "--out", tmp_path / "r.toml", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert tomllib.loads((tmp_path / "r.toml").read_text())["family"] == "linear"
    assert "chain 1 = tower A" in res.stdout
    assert "warning: Klipper's configuration has no masses: m_plate = 0.15 kg" in res.stderr
    res = run(ROSTOCK, cwd=tmp_path)
    assert res.returncode == 0 and (tmp_path / "deltagen-out" / f"{ROSTOCK.stem}.toml").is_file()


@pytest.mark.parametrize("args, match", [
    (["--out", "r.json"], "--out = 'r.json': must be a file ending in .toml"),
    (["--masses", "m_plate=x"], "m_plate = 'x' is not a number"),
    (["--name", " "], "--name = ' ': empty"),
    (["--symmetrize"], "--symmetrize: the towers of "),
])
def test_command_errors_are_one_line(tmp_path, args, match):
    res = run(ROSTOCK, *args, cwd=tmp_path)
    assert res.returncode == 2 and res.stderr.count("\n") == 1, res.stderr
    assert match in res.stderr


def test_command_refuses_asymmetric_towers_unless_told(tmp_path):
    cfg = write(tmp_path, CALIBRATED)
    res = run(cfg, "--out", tmp_path / "r.toml", cwd=tmp_path)
    assert res.returncode == 2 and "[stepper_a] angle = 210.35 deg" in res.stderr
    assert not (tmp_path / "r.toml").exists()
    res = run(cfg, "--out", tmp_path / "r.toml", "--symmetrize", cwd=tmp_path)
    assert res.returncode == 0 and "APPROXIMATION (--symmetrize)" in res.stdout


def test_the_converted_robot_obeys_the_linear_rules():
    """The written parameters pass the linear Delta's own rules, and masses given that
    break one are refused by name before any file is written."""
    masses, given = parse_masses("m_carriage=0,m_forearm=0")
    with pytest.raises(ValueError, match=r"the converted robot: m_carriage = 0.0 kg, "
                       r"r_forearm m_forearm = 0.0 kg"):
        import_klipper(ROSTOCK, masses=masses, given=given)
