"""The robot file (linear Delta) written from a Klipper delta: parameters and comments.

``robot_file_text`` writes the nine parameters of the linear Delta (r_a, r_b,
l_b, m_plate, m_payload, m_forearm, m_carriage, r_forearm, g) from the
geometry and mapping of ``deltagen.description.klipper`` and the masses of ``LinearMasses``.
Klipper's configuration holds no masses: those not given by the user are
``ASSUMED_MASSES``, plausible for a Kossel-class printer and marked ASSUMED in
the file, to be replaced by weighed ones.  The same input gives the same bytes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path

from .klipper import MM_PER_M, TOWERS, KlipperDelta, TowerMap, load_klipper_delta, tower_map
from .klipper_cfg import KlipperConfigError, header_comment
from .linear_params import LINEAR_PARAM_NAMES, LinearRobotParams



@dataclass(frozen=True)
class LinearMasses:
    """The linear Delta's non-geometric parameters (kg, ratio, m/s^2).

    Defaults: ASSUMED for a Kossel-class printer, none from Klipper: an effector
    with hotend and fan 0.15 kg, one pair of carbon rods with ball cups 0.03 kg,
    one carriage with its joint pair 0.10 kg, no payload, g = 9.81.  Half of
    each forearm lumped at its carriage (r_forearm = 1/2): a uniform rod's
    weight acts at its middle, so the lumped gravity is then the rods' exactly
    (tests/test_mujoco_linear.py; Codourey's 2/3 is the rotary Delta's choice).
    """

    m_plate: float = 0.15
    m_payload: float = 0.0
    m_forearm: float = 0.03
    m_carriage: float = 0.10
    r_forearm: float = 0.5
    g: float = 9.81


ASSUMED_MASSES = LinearMasses()
#: The fields a Klipper configuration cannot give and the file marks ASSUMED.
ASSUMABLE = ("m_plate", "m_forearm", "m_carriage")
MASS_UNITS = {"m_plate": "kg", "m_payload": "kg", "m_forearm": "kg", "m_carriage": "kg",
              "r_forearm": "1", "g": "m/s^2"}


def parse_masses(text: str | None, option: str = "--masses") -> tuple[LinearMasses, frozenset]:
    """'m_plate=0.2,m_carriage=0.12' -> (masses with those replaced, the names given).
    Each name once, each value finite and >= 0 (r_forearm at most 1)."""
    if text is None:
        return ASSUMED_MASSES, frozenset()
    if not text.strip():
        raise ValueError(f"{option} = {text!r}: empty; give NAME=VALUE pairs or leave it out")
    given: dict[str, float] = {}
    for item in text.split(","):
        name, _, raw = (t.strip() for t in item.partition("="))
        if name not in MASS_UNITS:
            raise ValueError(f"{option} = {text!r}: unknown field {name!r}; fields are "
                             f"{', '.join(MASS_UNITS)}")
        if name in given:
            raise ValueError(f"{option} = {text!r}: {name} given twice")
        try:
            value = float(raw)
        except ValueError:
            raise ValueError(f"{option} = {text!r}: {name} = {raw!r} is not a number") from None
        high = 1.0 if name == "r_forearm" else math.inf
        if not (math.isfinite(value) and 0.0 <= value <= high):
            bound = "in [0, 1]" if name == "r_forearm" else "finite and >= 0"
            raise ValueError(f"{option} = {text!r}: {name} = {value!r} {MASS_UNITS[name]} "
                             f"must be {bound}")
        given[name] = value
    values = {f.name: given.get(f.name, getattr(ASSUMED_MASSES, f.name))
              for f in fields(LinearMasses)}
    return LinearMasses(**values), frozenset(given)


def linear_params(tmap: TowerMap, masses: LinearMasses) -> dict[str, float]:
    """The nine parameters in order: r_a = delta_radius, r_b = 0, l_b = arm length
    (m), then ``masses``."""
    values = {"r_a": tmap.delta_radius / MM_PER_M, "r_b": 0.0,
              "l_b": tmap.arm_length / MM_PER_M}
    values.update({f.name: float(getattr(masses, f.name)) for f in fields(LinearMasses)})
    return {n: values[n] for n in LINEAR_PARAM_NAMES}


def reflected_mass_per_inertia(travel_per_turn_mm: float) -> float:
    """Apparent mass along the rail (kg) per kg m^2 of rotor inertia: (2 pi / travel)^2."""
    return (2.0 * math.pi * MM_PER_M / travel_per_turn_mm) ** 2


def _source_lines(delta: KlipperDelta, tmap: TowerMap, source: str) -> list[str]:
    towers = [TOWERS[k].upper() for k in tmap.chains]
    lines = [f"# Linear Delta imported by `deltagen import-klipper` from {source}, a Klipper",
             "# configuration (kinematics: delta); the values in effect after includes and SAVE_CONFIG:",
             f"#   delta_radius {delta.delta_radius:.6g} mm, print_radius {delta.print_radius:.6g} mm"]
    for k, t in enumerate(TOWERS):
        lines.append(f"#   stepper_{t}: angle {delta.angles[k]:.6g} deg, arm_length "
                     f"{delta.arm_lengths[k]:.6g} mm, position_endstop "
                     f"{delta.position_endstops[k]:.6g} mm")
    lines += [f"#   {option} from the SAVE_CONFIG block (calibrated)"
              for option, origin in delta.origins if origin.endswith("SAVE_CONFIG block")]
    homed = [(delta.position_endstops[k] + math.sqrt(delta.arm_lengths[k] ** 2
                                                     - delta.delta_radius ** 2)) / MM_PER_M
             for k in tmap.chains]
    steppers = ", ".join(f"stepper_{t.lower()}" for t in towers)
    lines += [
        f"# Mapping: chain 1, 2, 3 = tower {', '.join(towers)} ({steppers}).",
        f"# The model's +x points at chain 1: X = Rz(-{tmap.rotation_deg:.6g} deg) X_klipper / 1000;",
        "# q_i = stepper position / 1000 (m), the model's z = 0 being Klipper's bed plane raised by",
        "# the height of the effector's joints above the nozzle tip (Klipper has no such height).",
        f"# Homed (carriages at the endstops): q = {', '.join(f'{v:.6g}' for v in homed)} m.",
        f"# Print volume (Klipper's limits): radius {delta.build_radius():.6g} mm about the axis, z from",
        f"# {delta.minimum_z:.6g} to {min(delta.position_endstops):.6g} mm (the model's X likewise, in m).",
        "# r_a - r_b = delta_radius; Klipper gives only the difference, which is all the model",
        "# uses (the plate only translates), so r_b = 0."]
    if not tmap.exact:
        lines += [
            "# APPROXIMATION (--symmetrize): Klipper's towers are not symmetric; the model has towers",
            f"# 120 deg apart from {tmap.rotation_deg:.6g} deg and the mean arm {tmap.arm_length:.6g} mm "
            f"(deviations {', '.join(f'{d:+.3g}' for d in tmap.angle_deviations_deg)} deg,",
            f"# {', '.join(f'{d:+.3g}' for d in tmap.arm_deviations_mm)} mm per chain), which moves the toolhead by up to",
            f"# {tmap.worst_position_error_mm:.3g} mm and the carriage heights by up to {tmap.worst_height_error_mm:.3g} mm over the print area",
            f"# (radius {delta.build_radius():.6g} mm)."]
    return lines


def _inertia_lines(delta: KlipperDelta) -> list[str]:
    travels = {t for t in delta.rotation_distances if t is not None}
    if not travels:
        return []
    per = ", ".join(f"{reflected_mass_per_inertia(t):.6g}" for t in sorted(travels))
    return ["# The model has no motor inertia: a rotor of inertia J (kg m^2) acts along the rail as",
            f"# an extra mass J (2 pi / travel)^2 = {per} kg per kg m^2 (rotation_distance over the",
            "# gear ratio); it is inertia, not weight, so it is not part of m_carriage."]


def robot_file_text(delta: KlipperDelta, tmap: TowerMap, masses: LinearMasses,
                    given: frozenset, name: str, source: str,
                    header: tuple[str, ...] = ()) -> str:
    """The TOML robot file (family "linear") of the Klipper delta, with comments that
    state the source values, the mapping and which values are ASSUMED; ``header``:
    the configuration's own leading comment, kept as its description."""
    params = linear_params(tmap, masses)
    assumed = [n for n in ASSUMABLE if n not in given]
    lines = _source_lines(delta, tmap, source)
    if header:
        lines += ["# The configuration's own header:"] + [f"#   {h}".rstrip() for h in header]
    lines += _inertia_lines(delta)
    if assumed:
        lines += [f"# ASSUMED: Klipper's configuration has no masses; {', '.join(assumed)} below are",
                  "# placeholders of plausible size for a Kossel-class printer: weigh the parts and edit them."]
    notes = {"r_a": "m, delta_radius", "r_b": "m", "l_b": "m, arm_length",
             "m_payload": "kg" if "m_payload" in given else "kg, none on a printer",
             "r_forearm": "of a forearm at its carriage: the rods' weight exactly",
             "g": "m/s^2"}
    lines += ['family = "linear"', f"name = {_toml_string(name)}", "", "[params]"]
    for n, v in params.items():
        note = notes.get(n) or ("kg, ASSUMED" if n in assumed else "kg")
        lines.append(f"{n + ' = ' + repr(v):<34}# {note}")
    return "\n".join(lines) + "\n"


def _toml_string(text: str) -> str:
    """A TOML basic string."""
    escaped = "".join(c if c.isprintable() and c not in '"\\' else f"\\u{ord(c):04x}"
                      for c in text)
    return f'"{escaped}"'


@dataclass(frozen=True)
class KlipperImport:
    """What ``import_klipper`` found and wrote: geometry, mapping and the file text."""

    delta: KlipperDelta
    tmap: TowerMap
    masses: LinearMasses
    assumed: tuple[str, ...]
    text: str


def import_klipper(path: str | Path, name: str | None = None, symmetrize: bool = False,
                   masses: LinearMasses = ASSUMED_MASSES,
                   given: frozenset = frozenset()) -> KlipperImport:
    """Read the Klipper configuration ``path`` and write its robot file text.
    ``name`` defaults to the file's stem; the source is named by its file name only
    (the text does not depend on the folder)."""
    path = Path(path)
    delta = load_klipper_delta(path)
    tmap = tower_map(delta, symmetrize)
    assumed = tuple(n for n in ASSUMABLE if n not in given)
    label = name if name is not None else (
        f"{path.stem} (Klipper delta{', masses assumed' if assumed else ''})")
    if not label.strip():
        raise KlipperConfigError(f"--name = {name!r}: empty")
    LinearRobotParams.from_mapping(linear_params(tmap, masses),
                                   source=f"{path}: the converted robot")
    text = robot_file_text(delta, tmap, masses, given, label, path.name,
                           header_comment(path))
    return KlipperImport(delta, tmap, masses, assumed, text)
