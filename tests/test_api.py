"""The Python layer: robot descriptions, validation messages, errors with the state."""

from __future__ import annotations

import inspect
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from deltagen.api import BadInputError, Delta, SingularError, UnreachableError, ik_reach_gap
from deltagen.description.params import (PARAM_NAMES, PRESETS_DIR, ImplausibleParameterWarning,
                             RobotDescriptionError, RobotParams, load_preset, load_robot,
                             preset_names)

README = Path(__file__).resolve().parents[1] / "README.md"
RL5 = load_preset("autonox_rl5")


def _readme_block(tag: str, lang: str) -> str:
    text = README.read_text(encoding="utf-8")
    match = re.search(rf"<!-- snippet: {tag}(?![\w-])[^>]*-->\n```{lang}\n(.*?)```", text,
                      re.DOTALL)
    assert match, f"README has no {lang} block tagged {tag!r}"
    return match.group(1)


def test_readme_python_session_prints_what_the_readme_shows(capsys):
    """The session runs, and prints exactly the README's output block (the gap
    it once showed as a comment, 1.6292 m, was never compared and was wrong)."""
    exec(compile(_readme_block("python-session", "python"), "README.md", "exec"), {})
    printed = capsys.readouterr().out
    assert printed == _readme_block("python-session-output", "text")
    # and the number is the hand calculation straight below the base
    gap = float(re.search(r"by ([0-9.]+) m", printed).group(1))
    assert gap == pytest.approx(np.hypot(RL5.r_a - RL5.r_b, 3.0) - RL5.l_a - RL5.l_b, abs=5e-4)


def test_every_preset_loads_and_matches_the_conventions_numbers():
    names = sorted(p.stem for p in PRESETS_DIR.glob("*.toml"))
    rotary = ["autonox_rl5", "clavel_delta", "hobby_delta", "irb360_like"]
    assert names == sorted(rotary + ["irb360_like_4axis", "seemecnc_rostock_max_v2"])
    assert preset_names() == rotary and preset_names("linear") == ["seemecnc_rostock_max_v2"]
    assert preset_names("four_axis") == ["irb360_like_4axis"]
    assert RL5.as_tuple()[:4] == (0.330, 0.125, 0.420, 1.055)
    irb = load_preset("irb360_like")
    assert irb.r_a == pytest.approx(np.sqrt(3) / 6 * 0.567, rel=1e-15)


VALID = dict(zip(PARAM_NAMES, RL5.as_tuple()))


@pytest.mark.parametrize("field, value, message", [
    ("l_a", -0.4, r"l_a = -0\.4 m: must be >= 1e-15"),
    ("l_b", 0.0, r"l_b = 0\.0 m: must be >= 1e-15"),
    ("m_arm", -1.0, r"m_arm = -1\.0 kg: must be 0 or >= 1e-15"),
    ("i_motor", -0.1, r"i_motor = -0\.1 kg m\^2: must be 0 or >= 1e-30"),
    ("m_plate", 3e-200, r"m_plate = 3e-200 kg: must be 0 or >= 1e-15"),
    ("g", 1e-317, r"g = 1e-317 m/s\^2: must be 0 or >= 1e-15"),
    ("r_forearm", 1.5, r"r_forearm = 1\.5 1: must be <= 1\.0"),
    ("g", float("nan"), r"g = nan: must be finite"),
    ("l_a", 420.0, r"l_a = 420\.0 m: outside the plausible range .*millimetres given\?"),
    ("m_plate", 3594.0, r"m_plate = 3594\.0 kg: outside the plausible range .*grams given\?"),
    ("l_b", 0.05, r"l_a \+ l_b = .* must have l_a \+ l_b > \|r_a - r_b\|"),
    ("r_a", "0.33", r"r_a = '0\.33': must be a number \(m\)"),
])
def test_each_rule_names_field_value_and_rule(field, value, message):
    values = dict(VALID, **{field: value})
    if field == "l_b" and value == 0.05:
        values.update(r_a=0.9, l_a=0.1)
    with pytest.raises(RobotDescriptionError, match=message):
        RobotParams.from_mapping(values)


def test_unknown_and_missing_fields_are_listed(tmp_path):
    with pytest.raises(RobotDescriptionError, match=r"unknown field\(s\) l_c for a rotary Delta; known fields"):
        RobotParams.from_mapping(dict(VALID, l_c=1.0))
    partial = {k: v for k, v in VALID.items() if k not in ("m_arm", "l_b")}
    with pytest.raises(RobotDescriptionError, match=r"missing field\(s\) l_b, m_arm"):
        RobotParams.from_mapping(partial)
    bad = tmp_path / "robot.toml"
    bad.write_text("[params\nr_a = 1\n")
    with pytest.raises(RobotDescriptionError, match="cannot read robot description"):
        load_robot(bad)
    bad.write_text("r_a = 1\n")
    with pytest.raises(RobotDescriptionError, match=r"missing table \[params\]"):
        load_robot(bad)
    with pytest.raises(RobotDescriptionError, match="unknown preset 'rl6'; known presets: "):
        load_preset("rl6")


def _toml(path: Path, top: str = "", values: dict | None = None) -> Path:
    body = "\n".join(f"{k} = {v!r}" for k, v in (values or VALID).items())
    path.write_text(f"{top}[params]\n{body}\n", encoding="utf-8")
    return path


def test_keys_above_the_params_table_are_an_error_naming_them(tmp_path):
    assert load_robot(_toml(tmp_path / "ok.toml", 'name = "RL5"\n')) == RL5
    stray = _toml(tmp_path / "mars.toml", 'name = "Mars"\ng = 3.71\nr_forearm = 0.5\n')
    with pytest.raises(RobotDescriptionError,
                       match=r"mars\.toml: top-level key\(s\) g, r_forearm outside the table "
                             r"\[params\]"):
        load_robot(stray)


def test_an_integer_too_large_for_a_float_names_the_field(tmp_path):
    from dataclasses import replace
    with pytest.raises(RobotDescriptionError, match=r"l_a = 10000000\.\.\. \(401 digits\): "
                                                    r"too large for a float \(m\)"):
        replace(RL5, l_a=10 ** 400)
    big = tmp_path / "big.toml"
    text = _toml(tmp_path / "t.toml").read_text()
    big.write_text(text.replace("l_a = 0.42", "l_a = 1" + "0" * 400))
    with pytest.raises(RobotDescriptionError, match=r"big\.toml: l_a = .*too large for a float"):
        load_robot(big)
    huge = tmp_path / "huge.toml"  # beyond Python's int-to-str limit of 4300 digits
    huge.write_text(big.read_text().replace("1" + "0" * 400, "1" + "0" * 5000))
    with pytest.raises(RobotDescriptionError, match=r"huge\.toml: cannot read robot description"):
        load_robot(huge)


def test_numpy_scalars_are_numbers_but_bool_str_complex_are_not():
    from dataclasses import replace
    assert replace(RL5, l_a=np.float32(0.42)).l_a == float(np.float32(0.42))
    robot = replace(RL5, l_a=np.int64(1), m_payload=np.float64(0.5))
    assert type(robot.l_a) is float and robot.l_a == 1.0 and robot.m_payload == 0.5
    for bad in (True, np.bool_(True), "0.42", 0.42j, np.complex128(0.42)):
        with pytest.raises(RobotDescriptionError, match=r"l_a = .*: must be a number \(m\)"):
            replace(RL5, l_a=bad)


def test_a_file_that_is_not_utf8_is_named(tmp_path):
    bad = tmp_path / "utf16.toml"
    bad.write_bytes(_toml(tmp_path / "t.toml").read_text().encode("utf-16"))
    with pytest.raises(RobotDescriptionError, match=r"utf16\.toml: cannot read robot "
                                                    r"description: not UTF-8"):
        load_robot(bad)


def test_a_robot_without_arm_inertia_is_rejected():
    """With i_motor, m_arm and m_elbow all 0 the arm inertia about the motor axes is
    0 and M = m_nt J^T J is singular at every type-1 state (or M = 0): rejected by
    name, as the kernels do (DELTA_BAD_INPUT).  A plate mass alone is not enough."""
    zero = dict(VALID, **{n: 0.0 for n in ("m_plate", "m_payload", "m_forearm", "m_arm",
                                             "m_elbow", "i_motor")})
    for robot in (zero, dict(zero, m_plate=0.1)):
        with pytest.raises(RobotDescriptionError, match=r"i_motor, m_arm, m_elbow are all 0: "
                                                        r"the rule is i_motor > 0 or m_arm > 0"):
            RobotParams.from_mapping(robot)
    # one of the three is enough: M >= (i_motor + l_a^2 (m_arm/3 + m_elbow)) 1
    assert RobotParams.from_mapping(dict(zero, i_motor=1e-4)).i_motor == 1e-4
    assert RobotParams.from_mapping(dict(zero, m_arm=0.1)).m_arm == 0.1
    assert RobotParams.from_mapping(dict(zero, m_elbow=0.1)).m_elbow == 0.1


@pytest.mark.parametrize("module", ["delta_linear_model", "delta4_model"])
def test_delta_refuses_the_kernels_of_another_family(module):
    with pytest.raises(ValueError, match=rf"Delta\.module = '{module}': not a rotary Delta's "
                                         r"kernels \(its PARAMS are another family's\)"):
        Delta(RL5, module)


def test_presets_are_names_not_paths():
    for name in ("/tmp/x/int", "../robots/autonox_rl5", str(PRESETS_DIR / "autonox_rl5")):
        with pytest.raises(RobotDescriptionError, match=r"a preset is a name, not a path: give "
                                                        r"a robot file with --robot FILE\); "
                                                        r"known presets: autonox_rl5, "):
            load_preset(name)


def test_an_unknown_model_module_is_named_with_the_emitted_ones(model):
    for module, why in (("bogus", "unknown model module 'bogus'"),
                        ("../python/delta_model", "must be a module name, not a path")):
        with pytest.raises(ValueError, match=rf"Delta\.module: .*{re.escape(why)}.*"
                                             r"emitted modules in .*: (\w+, )*delta_model, "):
            Delta(RL5, module)


def test_unreachable_ik_names_the_point_the_arm_and_the_gap():
    robot = Delta(RL5)
    x = np.array([[0.0, 0.0, -0.9], [0.0, 0.0, -3.0]])
    with pytest.raises(UnreachableError) as err:
        robot.ik(x)
    text = str(err.value)
    assert "index (1,)" in text and "x = [ 0.  0. -3.]" in text and "1 of 2" in text
    gap = float(re.search(r"by ([0-9.e+-]+) m", text).group(1))
    # Straight below the base, in every arm's plane: the nearest elbow position
    # is l_a from the motor axis towards the point, which lies rho from the axis.
    rho = np.hypot(RL5.r_a - RL5.r_b, 3.0)
    assert gap == pytest.approx(rho - RL5.l_a - RL5.l_b, rel=1e-5)


def test_reach_gap_is_zero_on_the_workspace_boundary():
    robot = Delta(RL5)
    q = np.array([0.4, 0.3, 0.5])
    x = robot.fk(q)
    arm, gap = ik_reach_gap(RL5, x)
    assert gap < 0           # inside: every arm has slack
    # Move along -z until arm reach fails; the gap there is the overshoot.
    far = x + np.array([0.0, 0.0, -2.0])
    arm, gap = ik_reach_gap(RL5, far)
    assert gap > 0 and robot.kernels.ik_with_status(RL5.as_tuple(), far)[1] == 1


def test_bad_x_and_singular_states_raise_their_own_errors():
    robot = Delta(RL5)
    q = np.array([0.2, 0.3, 0.4])
    with pytest.raises(BadInputError, match=r"inverse_dynamics: the result overflows \(inputs, or "
                                            r"parameters, far outside the robot's scale\) \(q = "):
        robot.inverse_dynamics(q, [1e200, 0.0, 0.0], np.zeros(3))
    with pytest.raises(BadInputError, match="x does not close the loops with q"):
        robot.jacobian(q, robot.fk(q) + 1e-3)
    with pytest.raises(BadInputError, match=r"inverse_dynamics: non-finite input \(q = "):
        robot.inverse_dynamics([0.1, np.nan, 0.2], np.zeros(3), np.zeros(3))
    with pytest.raises(BadInputError) as exc:   # finite inputs: the message's x branch
        robot.inverse_dynamics(q, [1e200, 0.0, 0.0], np.zeros(3))
    assert "x does not close" not in str(exc.value) and "x =" not in str(exc.value)
    with pytest.raises(BadInputError, match=r"x does not close the loops with q \(pass the x that "
                                            r"fk gives for this q\), or the result overflows"):
        robot.jacobian(q, robot.fk(q) + 1e-3)
    with pytest.raises(UnreachableError, match="no assembly"):
        robot.fk([0.0, np.pi, 0.0])
    pure = Delta(RobotParams(0.2, 0.05, 0.2, 0.15 + 0.2 * float(np.cos(0.5)),
                             0.3, 0.0, 0.1, 0.2, 0.02, 1e-3, 2.0 / 3.0, 9.81))
    with pytest.raises(SingularError, match="singular state"):
        pure.jacobian(np.full(3, 0.5), [0.0, 0.0, -0.2 * float(np.sin(0.5))])


def test_methods_agree_with_the_raw_kernels(model):
    robot = Delta(RL5)
    q = np.array([[0.1, 0.2, 0.3], [0.5, 0.4, 0.6]])
    x = model.fk(RL5.as_tuple(), q)
    np.testing.assert_array_equal(robot.mass_matrix(q), model.mass_matrix(RL5.as_tuple(), q, x))
    np.testing.assert_array_equal(robot.inverse_dynamics(q, q, q),
                                  model.inverse_dynamics(RL5.as_tuple(), q, q, q))


# ------------------------------------------------------------------ every field, [limits]
@pytest.mark.parametrize("left_out", ["g", "r_forearm"])
def test_g_and_r_forearm_are_required_like_every_field(tmp_path, left_out):
    """They had silent defaults (9.81, 2/3): a robot file without them loaded."""
    partial = {k: v for k, v in VALID.items() if k != left_out}
    with pytest.raises(RobotDescriptionError, match=rf"robot\.toml: missing field\(s\) "
                                                    rf"{left_out} \(every field is required\)"):
        load_robot(_toml(tmp_path / "robot.toml", values=partial))
    with pytest.raises(TypeError, match=rf"missing 1 required positional argument: '{left_out}'"):
        RobotParams(**partial)


def test_a_limits_table_is_allowed_and_ignored_other_tables_are_not(tmp_path):
    path = _toml(tmp_path / "rl5.toml", 'name = "RL5"\n')
    path.write_text(path.read_text() + "\n[limits]\ntau_max = [150.0, 150.0, 150.0]\n")
    assert load_robot(path) == RL5
    junk = _toml(tmp_path / "junk.toml")
    junk.write_text(junk.read_text() + "\n[extras]\ncolour = 'red'\n")
    with pytest.raises(RobotDescriptionError, match=r"junk\.toml: top-level key\(s\) extras "
                                                    r"outside the table \[params\]"):
        load_robot(junk)
    with pytest.raises(RobotDescriptionError, match=r"named\.toml: name = 5 must be a string"):
        load_robot(_toml(tmp_path / "named.toml", "name = 5\n"))
    flat = _toml(tmp_path / "flat.toml", "limits = 5\n")
    with pytest.raises(RobotDescriptionError, match=r"flat\.toml: limits = 5 must be a table "
                                                    r"\[limits\]"):
        load_robot(flat)


# ------------------------------------------------------------------ implausible masses
MASSES = ("m_plate", "m_payload", "m_forearm", "m_arm", "m_elbow")
HOBBY = load_preset("hobby_delta")


def in_grams(robot: RobotParams, names=MASSES) -> dict:
    values = dict(zip(PARAM_NAMES, robot.as_tuple()))
    return dict(values, **{n: 1000.0 * values[n] for n in names})


def test_the_presets_and_the_canonical_robots_have_plausible_masses():
    from conftest import ROBOTS
    from deltagen.description.params import mass_warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for name in preset_names():
            load_preset(name)
        for name, p in ROBOTS:
            assert mass_warnings(RobotParams(*p).as_tuple()) == [], name


@pytest.mark.parametrize("preset", ["hobby_delta", "clavel_delta"])
def test_masses_in_grams_warn_and_name_grams(tmp_path, preset):
    """The hobby Delta with m_plate = 50, m_arm = 30 (grams) loaded silently.
    (The RL5 and the IRB 360-like in grams are errors already: m_plate 3594 kg
    and m_arm 1500 kg exceed the plausible range, 1000 kg.)"""
    grams = in_grams(load_preset(preset))
    path = _toml(tmp_path / "grams.toml", values=grams)
    with pytest.warns(ImplausibleParameterWarning,
                      match=r"grams\.toml: m_plate \+ 3 \(m_forearm \+ m_arm \+ m_elbow\) = "
                            r".* kg of moving parts outweigh a solid steel cube with edge l_a = "
                            r".*masses are in kilograms \(grams given\?\)"):
        robot = load_robot(path)
    assert robot.m_arm == grams["m_arm"]  # a warning: the robot is still built
    with pytest.warns(ImplausibleParameterWarning, match=r"^m_plate \+ 3 .*grams given\?"):
        RobotParams(**grams)


def test_the_steel_cube_bound_is_where_the_rule_puts_it():
    """m_moving just below 7850 l_a^3 kg: no warning; just above: a warning."""
    cube = 7850.0 * HOBBY.l_a ** 3
    share = cube / (1.0 + 3.0 * 3.0)  # m_plate = share, m_forearm = m_arm = m_elbow = share
    values = dict(in_grams(HOBBY, ()), m_plate=share, m_forearm=share, m_arm=share,
                  m_elbow=share)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        RobotParams(**dict(values, m_plate=0.999 * share))
    with pytest.warns(ImplausibleParameterWarning, match="solid steel cube"):
        RobotParams(**dict(values, m_plate=1.01 * share))


def test_a_payload_in_grams_warns():
    """m_payload = 500 (g) on the hobby Delta: 2300 times its moving parts."""
    values = dict(in_grams(HOBBY, ()), m_payload=500.0)
    with pytest.warns(ImplausibleParameterWarning,
                      match=r"^m_payload = 500 kg is more than 100 times the moving parts "
                            r"\(0\.215 kg\); masses are in kilograms \(grams given\?\)"):
        RobotParams(**values)
    with warnings.catch_warnings():  # 50 times: a heavy but possible payload
        warnings.simplefilter("error")
        RobotParams(**dict(values, m_payload=50 * 0.215))


def test_the_cli_prints_the_warning_in_one_line(tmp_path):
    grams = _toml(tmp_path / "grams.toml", values=in_grams(HOBBY))
    (tmp_path / "out").mkdir()
    res = subprocess.run([sys.executable, "-m", "deltagen", "workspace", "--robot", str(grams),
                          "--grid", "9", "--out", str(tmp_path / "out")],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert res.stderr.startswith(f"deltagen: warning: {grams}: m_plate + 3 "), res.stderr
    assert res.stderr.count("\n") == 1 and "(grams given?)" in res.stderr, res.stderr

# ------------------------------------------------------------ every kernel a method
MODULES = ("delta_model", "delta_rod_model")
STATE = {"q": np.array([[0.1, 0.2, 0.3], [0.5, 0.4, 0.6]]),
         "qd": np.array([[1.0, -0.5, 0.2], [0.3, 0.0, -1.1]]),
         "qdd": np.array([[10.0, 0.0, -5.0], [-3.0, 7.0, 2.0]]),
         "tau": np.array([[20.0, -10.0, 5.0], [0.0, 40.0, -15.0]])}


def _kernel_args(raw, robot: Delta) -> dict:
    """Keyword arguments for the raw kernel's state inputs (x from fk)."""
    names = list(inspect.signature(raw).parameters)[1:]
    state = dict(STATE, x=robot.kernels.fk(robot.p, STATE["q"]))
    return {n: state[n] for n in names}


@pytest.mark.parametrize("module", MODULES)
def test_delta_has_every_kernel_of_the_emitted_module_and_agrees_with_it(module):
    """Enumerated from the module itself, so a new kernel without a method fails here."""
    from deltagen.api import emitted_kernel_names

    robot = Delta(RL5, module)
    names = emitted_kernel_names(robot.kernels)
    assert len(names) == 17 and "regressor" in names and "control_terms" in names
    assert robot.kernel_names() == names
    for name in names:
        raw = getattr(robot.kernels, name)
        kwargs = _kernel_args(raw, robot)
        method = getattr(Delta, name, None)
        assert callable(method), f"Delta has no method {name}"
        assert "(..., " in method.__doc__, f"Delta.{name}: docstring without the shape"
        got, want = getattr(robot, name)(**kwargs), raw(robot.p, **kwargs)
        if isinstance(want, tuple):                  # control_terms: (x, J, M, c, g)
            assert isinstance(got, tuple) and len(got) == len(want), name
        else:
            got, want = (got,), (want,)
        for a, b in zip(got, want):
            np.testing.assert_array_equal(a, b, err_msg=name)


NEW = ("forearm_force", "regressor", "inverse_dynamics_derivatives",
       "forward_dynamics_derivatives")


@pytest.mark.parametrize("name", NEW)
def test_the_added_methods_raise_errors_naming_kernel_and_state(name):
    robot = Delta(RL5, "delta_rod_model")
    third = "tau" if name.startswith("forward") else "qdd"
    q = np.array([[0.1, 0.2, 0.3], [0.0, np.pi, 0.0]])
    with pytest.raises(UnreachableError, match=rf"{name} at index \(1,\): the three forearm "
                                               r"spheres do not meet.*q = \[0\. +3\.14"):
        getattr(robot, name)(q, STATE["qd"], STATE[third])
    with pytest.raises(BadInputError, match=rf"{name}: non-finite input \(q = \[0\.1 +nan"):
        getattr(robot, name)([0.1, np.nan, 0.3], np.zeros(3), np.zeros(3))


@pytest.mark.parametrize("module, k", [("delta_model", 3), ("delta_rod_model", 4)])
def test_regressor_times_base_parameters_is_the_inverse_dynamics(module, k):
    robot = Delta(RL5, module)
    q, qd, qdd = STATE["q"], STATE["qd"], STATE["qdd"]
    y = robot.regressor(q, qd, qdd)
    assert y.shape == (2, 3, k) and len(robot.base_parameter_names) == k
    tau = robot.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(y @ robot.base_parameters(), tau, rtol=0,
                               atol=1e-12 * np.abs(tau).max())


@pytest.mark.parametrize("module", MODULES)
def test_derivative_methods_hold_the_mass_matrix_and_its_inverse(module):
    """d tau/d qdd = M and d qdd/d tau = M^-1, and d tau/d q against a central difference."""
    robot = Delta(RL5, module)
    q, qd, qdd, tau = (STATE[n] for n in ("q", "qd", "qdd", "tau"))
    d_tau = robot.inverse_dynamics_derivatives(q, qd, qdd)
    d_qdd = robot.forward_dynamics_derivatives(q, qd, tau)
    assert d_tau.shape == d_qdd.shape == (2, 3, 3, 3)
    m = robot.mass_matrix(q)
    np.testing.assert_allclose(d_tau[:, 2], m, rtol=1e-12, atol=1e-12 * np.abs(m).max())
    np.testing.assert_allclose(d_qdd[:, 2] @ m, np.broadcast_to(np.eye(3), m.shape), atol=1e-10)
    h = 1e-6
    for j in range(3):
        e = np.eye(3)[j] * h
        fd = (robot.inverse_dynamics(q + e, qd, qdd) - robot.inverse_dynamics(q - e, qd, qdd))
        np.testing.assert_allclose(d_tau[:, 0, :, j], fd / (2 * h), rtol=1e-6,
                                   atol=1e-6 * np.abs(d_tau[:, 0]).max())


def test_forearm_forces_balance_the_plate():
    """Lumped model: the plate (mass m_nt) moves under gravity and the three forearm
    forces along the unit vectors s_i / l_b from plate joint to elbow (tension
    positive pulls the plate towards the elbow): m_nt (X-ddot + g z) = sum f_i s_i / l_b."""
    from deltagen.derivation.symbols import ARM_ANGLES

    robot = Delta(RL5)
    q, qd, qdd = STATE["q"], STATE["qd"], STATE["qdd"]
    f = robot.forearm_force(q, qd, qdd)
    x = robot.fk(q)
    xdd = np.einsum("nij,nj->ni", robot.jacobian(q), qdd) + robot.jdot_qdot(q, qd)
    m_nt = RL5.m_plate + RL5.m_payload + 3 * (1 - RL5.r_forearm) * RL5.m_forearm
    pull = np.zeros_like(x)
    for i, phi in enumerate(float(a) for a in ARM_ANGLES):
        radial = RL5.r_a - RL5.r_b + RL5.l_a * np.cos(q[:, i])
        centre = np.stack([np.cos(phi) * radial, np.sin(phi) * radial,
                           -RL5.l_a * np.sin(q[:, i])], -1)
        pull += f[:, i:i + 1] * (centre - x) / RL5.l_b
    np.testing.assert_allclose(pull, m_nt * (xdd + [0, 0, RL5.g]), rtol=1e-9,
                               atol=1e-9 * np.abs(pull).max())
