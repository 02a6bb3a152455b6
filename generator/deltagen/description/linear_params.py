"""The nine parameters of a linear Delta (three vertical rails), validated.

Order of the fields = order of the C struct ``delta_linear_params`` and of the
NumPy ``p`` sequence of ``delta_linear_model.py``.  SI units; ``r_forearm`` is
a ratio.  Carriage i slides on rail i at Rz(phi_i) [r_a, 0, .]; its joint pair
is at height q_i (docs/linear-delta.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .params import (NONZERO_MINIMUM, PLAUSIBLE, SCALE_LIMITS, CheckedParams,
                     RobotDescriptionError, _OP_WORDS, _OPS)
from .paramset import ParameterSet, Relation, Rule

LINEAR_PARAM_NAMES: tuple[str, ...] = (
    "r_a", "r_b", "l_b", "m_plate", "m_payload", "m_forearm", "m_carriage", "r_forearm", "g",
)
LINEAR_PARAM_UNITS: dict[str, str] = {
    "r_a": "m", "r_b": "m", "l_b": "m", "m_plate": "kg", "m_payload": "kg",
    "m_forearm": "kg", "m_carriage": "kg", "r_forearm": "1", "g": "m/s^2",
}
LINEAR_MASS_FIELDS = ("m_plate", "m_payload", "m_forearm", "m_carriage")

#: The forearms reach the rails from some plate position: the plate centre at the
#: axis is |r_a - r_b| from every rail (horizontally), the point nearest to all three.
LINEAR_CLOSING_RULE = "l_b > |r_a - r_b|"
#: Each carriage's lumped mass is positive, so M >= (m_carriage + r m_forearm) 1 is
#: positive definite at every state, type-1 singularities (a forearm perpendicular
#: to its rail, where J is singular) included.
LINEAR_INERTIA_RULE = ("m_carriage + r_forearm m_forearm > 0: each carriage's lumped mass is "
                       "positive, so the mass matrix is positive definite")


def linear_param_rules(real: str = "double") -> tuple[Rule, ...]:
    """Bound rules on single fields of the linear Delta for floating type ``real``
    (DELTA_BAD_INPUT when broken; the same limits as the rotary ``param_rules``)."""
    small, big = SCALE_LIMITS[real]
    least = NONZERO_MINIMUM[real]
    rules: list[Rule] = []
    for name in ("r_a", "r_b"):
        rules += [(name, ">=", 0.0), (name, "<=", big)]
    rules += [("l_b", ">=", small), ("l_b", "<=", big)]
    for name in (*LINEAR_MASS_FIELDS, "g"):
        rules += [(name, "0|>=", least["g" if name == "g" else "mass"]), (name, "<=", big)]
    return tuple(rules) + (("r_forearm", ">=", 0.0), ("r_forearm", "<=", 1.0))


LINEAR_PARAM_RULES = linear_param_rules("double")

LINEAR = ParameterSet(
    family="linear",
    names=LINEAR_PARAM_NAMES,
    units=tuple(LINEAR_PARAM_UNITS[n] for n in LINEAR_PARAM_NAMES),
    comments=(
        "base radius: origin to each rail (m)",
        "plate radius: plate centre to each lower joint pair (m)",
        "forearm length: carriage pair to plate pair (m)",
        "travelling plate mass (kg)",
        "payload mass (kg)",
        "mass of one forearm, both rods (kg)",
        "mass of one carriage with its joint pair (kg)",
        "share of forearm mass lumped at the carriage, in [0, 1]",
        "gravity magnitude (m/s^2), acting along -z",
    ),
    c_struct=(("double", "delta_linear_params"), ("float", "deltaf_linear_params")),
    rules=linear_param_rules,
    relations=(
        Relation("p->l_b > fabs{f}(p->r_a - p->r_b)", "l_b > numpy.abs(r_a - r_b)",
                 f"{LINEAR_CLOSING_RULE}: otherwise the forearms reach the rails nowhere",
                 LINEAR_CLOSING_RULE),
        Relation("p->m_carriage + p->r_forearm * p->m_forearm > 0",
                 "m_carriage + r_forearm * m_forearm > 0",
                 LINEAR_INERTIA_RULE, LINEAR_INERTIA_RULE),
    ),
    problems=lambda p: linear_parameter_problems(p),
)

#: The linear Delta the checks of ``deltagen generate`` and ``deltagen check`` use when
#: the robot given is rotary: a printer-sized machine, every number ASSUMED (no
#: published machine): rails at 0.2 m, plate joints at 0.04 m, forearms 0.3 m,
#: plate 0.3 kg, payload 0.1 kg, forearm 0.05 kg, carriage 0.4 kg, r = 2/3.
CHECK_LINEAR_ROBOT: tuple[float, ...] = (0.2, 0.04, 0.3, 0.3, 0.1, 0.05, 0.4, 2.0 / 3.0, 9.81)


_PLAUSIBLE = {n: PLAUSIBLE[n] for n in ("r_a", "r_b", "l_b", "m_plate", "m_payload",
                                        "m_forearm", "g")}
_PLAUSIBLE["m_carriage"] = PLAUSIBLE["m_arm"]


def linear_parameter_problems(p: tuple[float, ...]) -> list[str]:
    """Every rule the nine parameters break, as sentences naming field and value
    (empty if valid): finite values, ``LINEAR_PARAM_RULES``, the plausible unit
    ranges (Python layer only), ``LINEAR_CLOSING_RULE`` and ``LINEAR_INERTIA_RULE``."""
    if len(p) != len(LINEAR_PARAM_NAMES):
        return [f"p has {len(p)} entries, expected {len(LINEAR_PARAM_NAMES)} "
                f"({', '.join(LINEAR_PARAM_NAMES)})"]
    v = dict(zip(LINEAR_PARAM_NAMES, p))
    problems = [f"{n} = {x!r}: must be finite" for n, x in v.items() if not math.isfinite(x)]
    if problems:
        return problems
    for name, op, bound in LINEAR_PARAM_RULES:
        if not _OPS[op](v[name], bound):
            problems.append(f"{name} = {v[name]!r} {LINEAR_PARAM_UNITS[name]}: must be "
                            f"{_OP_WORDS.get(op, op)} {bound!r}")
    for name, (lo, hi, hint) in _PLAUSIBLE.items():
        if not problems and not lo <= v[name] <= hi:
            problems.append(f"{name} = {v[name]!r} {LINEAR_PARAM_UNITS[name]}: outside the "
                            f"plausible range [{lo!r}, {hi!r}] {LINEAR_PARAM_UNITS[name]}; {hint}")
    if not problems and not v["l_b"] > abs(v["r_a"] - v["r_b"]):
        problems.append(f"l_b = {v['l_b']!r} m, |r_a - r_b| = {abs(v['r_a'] - v['r_b'])!r} m: "
                        f"must have {LINEAR_CLOSING_RULE}, otherwise the forearms reach the "
                        "rails nowhere")
    if not problems and not v["m_carriage"] + v["r_forearm"] * v["m_forearm"] > 0:
        problems.append(f"m_carriage = {v['m_carriage']!r} kg, r_forearm m_forearm = "
                        f"{v['r_forearm'] * v['m_forearm']!r} kg: the rule is "
                        f"{LINEAR_INERTIA_RULE}")
    return problems


@dataclass(frozen=True)
class LinearRobotParams(CheckedParams):
    """The nine parameters of a linear Delta (SI units).

    r_a: base radius, origin to each rail (m).  r_b: plate radius, plate centre
    to each lower joint pair (m).  l_b: forearm length (m).  m_plate, m_payload:
    plate and payload (kg).  m_forearm: one forearm, both rods (kg).
    m_carriage: one carriage with its joint pair (kg).  r_forearm: share of the
    forearm mass lumped at the carriage.  g: gravity magnitude (m/s^2), along -z.

    Every field is required.  A broken rule is a RobotDescriptionError naming
    the field and the value.
    """

    r_a: float
    r_b: float
    l_b: float
    m_plate: float
    m_payload: float
    m_forearm: float
    m_carriage: float
    r_forearm: float
    g: float

    family = "linear"

    NAMES = LINEAR_PARAM_NAMES
    UNITS = LINEAR_PARAM_UNITS
    KIND = "a linear Delta"
    problems = staticmethod(linear_parameter_problems)


def load_linear_robot(path) -> LinearRobotParams:
    """Read a linear Delta's robot file (TOML: ``family = "linear"``, optional
    ``name``, table ``[params]`` with the nine fields, optional ``[limits]``) and
    validate it.  A file without ``family = "linear"`` is refused."""
    from .params import read_robot_file

    family, data = read_robot_file(path)
    if family != "linear":
        raise RobotDescriptionError(
            f"{path}: family = {family!r}{' (absent)' if 'family' not in data else ''}: not "
            'a linear Delta; a linear Delta\'s file says family = "linear" above [params]')
    return LinearRobotParams.from_mapping(data["params"], source=str(path))


def load_linear_preset(name: str) -> LinearRobotParams:
    """Load the linear preset ``robots/NAME.toml`` (``preset_names("linear")``)."""
    from .params import preset_path

    return load_linear_robot(preset_path(name, "linear"))


def load_any_robot(path):
    """The robot of any family's file: RobotParams (rotary, ``family`` absent or
    "rotary"), LinearRobotParams (``family = "linear"``) or FourAxisRobotParams
    (``family = "four_axis"``)."""
    from .four_axis_params import FourAxisRobotParams
    from .params import RobotParams, read_robot_file

    family, data = read_robot_file(path)
    cls = {"linear": LinearRobotParams, "four_axis": FourAxisRobotParams}.get(family,
                                                                              RobotParams)
    return cls.from_mapping(data["params"], source=str(path))
