"""The nineteen parameters of a four-axis Delta, validated: the rotary twelve, then seven.

Order = the C struct ``delta4_params`` and the NumPy ``p`` of ``delta4_model.py``.
SI units.  The seven fourth-axis fields:

  i_motor4       rotor and reflected gear inertia of motor 4 (kg m^2)
  i_tool         flange, tool and payload about z (kg m^2)
  m_shaft_upper  the tube hinged at the base joint, a uniform slender rod (kg)
  l_shaft_upper  its length (m)
  m_shaft_lower  the tube hinged at the plate joint (kg)
  l_shaft_lower  its length (m)
  h_shaft        height of the shaft's base joint above the origin (m)

Rules: the rotary twelve's (params.py); tube lengths within the scale limits
(> 0: the telescope must hold together somewhere); masses and inertias 0 or
normal numbers; |h_shaft| within the scale limit; i_motor4 + i_tool > 0 (the
fourth axis has inertia, so M = diag(M_3, i_4) is positive definite).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from . import params
from .paramset import ROTARY, ParameterSet, Relation, Rule

SHAFT_PARAM_NAMES: tuple[str, ...] = (
    "i_motor4", "i_tool", "m_shaft_upper", "l_shaft_upper", "m_shaft_lower",
    "l_shaft_lower", "h_shaft",
)
SHAFT_PARAM_UNITS: dict[str, str] = {
    "i_motor4": "kg m^2", "i_tool": "kg m^2", "m_shaft_upper": "kg", "l_shaft_upper": "m",
    "m_shaft_lower": "kg", "l_shaft_lower": "m", "h_shaft": "m",
}
FOUR_AXIS_PARAM_NAMES: tuple[str, ...] = params.PARAM_NAMES + SHAFT_PARAM_NAMES
FOUR_AXIS_UNITS: dict[str, str] = {**params.PARAM_UNITS, **SHAFT_PARAM_UNITS}

#: The fourth axis has inertia: M = diag(M_3, i_motor4 + i_tool) is then positive definite.
FOURTH_INERTIA_RULE = ("i_motor4 > 0 or i_tool > 0: the fourth axis has inertia, so the mass "
                       "matrix is positive definite")


def four_axis_rules(real: str = "double") -> tuple[Rule, ...]:
    """Bound rules on single fields (DELTA_BAD_INPUT when broken): the rotary ones, then
    the fourth axis's with the same scale limits."""
    small, big = params.SCALE_LIMITS[real]
    least = params.NONZERO_MINIMUM[real]
    rules = list(params.param_rules(real))
    for name in ("i_motor4", "i_tool"):
        rules += [(name, "0|>=", least["inertia"]), (name, "<=", big)]
    for name in ("m_shaft_upper", "m_shaft_lower"):
        rules += [(name, "0|>=", least["mass"]), (name, "<=", big)]
    for name in ("l_shaft_upper", "l_shaft_lower"):
        rules += [(name, ">=", small), (name, "<=", big)]
    return tuple(rules) + (("h_shaft", ">=", -big), ("h_shaft", "<=", big))


FOUR_AXIS_RULES = four_axis_rules("double")
_PLAUSIBLE = {
    "i_motor4": params.PLAUSIBLE["i_motor"], "i_tool": params.PLAUSIBLE["i_motor"],
    "m_shaft_upper": params.PLAUSIBLE["m_arm"], "m_shaft_lower": params.PLAUSIBLE["m_arm"],
    "l_shaft_upper": params.PLAUSIBLE["l_a"], "l_shaft_lower": params.PLAUSIBLE["l_a"],
    "h_shaft": (-10.0, 10.0, "lengths are in metres (millimetres given?)"),
}


def four_axis_problems(p: tuple[float, ...]) -> list[str]:
    """Every rule the nineteen parameters break, as sentences naming field and value
    (empty if valid): the rotary twelve's (params.parameter_problems), then finite
    values, FOUR_AXIS_RULES, the plausible unit ranges and FOURTH_INERTIA_RULE."""
    if len(p) != len(FOUR_AXIS_PARAM_NAMES):
        return [f"p has {len(p)} entries, expected {len(FOUR_AXIS_PARAM_NAMES)} "
                f"({', '.join(FOUR_AXIS_PARAM_NAMES)})"]
    problems = params.parameter_problems(tuple(p[:12]))
    v = dict(zip(FOUR_AXIS_PARAM_NAMES, p))
    problems += [f"{n} = {v[n]!r}: must be finite" for n in SHAFT_PARAM_NAMES
                 if not math.isfinite(v[n])]
    if problems:
        return problems
    for name, op, bound in FOUR_AXIS_RULES[len(params.PARAM_RULES):]:
        if not params._OPS[op](v[name], bound):
            problems.append(f"{name} = {v[name]!r} {FOUR_AXIS_UNITS[name]}: must be "
                            f"{params._OP_WORDS.get(op, op)} {bound!r}")
    for name, (lo, hi, hint) in _PLAUSIBLE.items():
        if not problems and not lo <= v[name] <= hi:
            problems.append(f"{name} = {v[name]!r} {FOUR_AXIS_UNITS[name]}: outside the "
                            f"plausible range [{lo!r}, {hi!r}] {FOUR_AXIS_UNITS[name]}; {hint}")
    if not problems and not (v["i_motor4"] > 0 or v["i_tool"] > 0):
        problems.append(f"i_motor4 and i_tool are both 0: the rule is {FOURTH_INERTIA_RULE}")
    return problems


FOUR_AXIS = ParameterSet(
    family="four_axis",
    names=FOUR_AXIS_PARAM_NAMES,
    units=tuple(FOUR_AXIS_UNITS[n] for n in FOUR_AXIS_PARAM_NAMES),
    comments=ROTARY.comments + (
        "rotor and reflected gear inertia of motor 4 (kg m^2)",
        "flange, tool and payload about z (kg m^2)",
        "upper shaft tube, hinged at the base joint (kg)",
        "length of the upper tube (m)",
        "lower shaft tube, hinged at the plate joint (kg)",
        "length of the lower tube (m)",
        "height of the shaft's base joint above the origin (m)",
    ),
    c_struct=(("double", "delta4_params"),),
    rules=four_axis_rules,
    relations=ROTARY.relations + (
        Relation("p->i_motor4 > 0 || p->i_tool > 0", "(i_motor4 > 0) | (i_tool > 0)",
                 FOURTH_INERTIA_RULE, FOURTH_INERTIA_RULE),
    ),
    problems=four_axis_problems,
)


@dataclass(frozen=True)
class FourAxisRobotParams(params.RotaryFields, params.CheckedParams):
    """The nineteen parameters of a four-axis Delta (SI units): the rotary twelve of
    ``RobotParams`` (same meaning, same rules, the same mass warnings), then
    i_motor4, i_tool (kg m^2), m_shaft_upper (kg), l_shaft_upper (m), m_shaft_lower
    (kg), l_shaft_lower (m), h_shaft (m).  Every field is required; a broken rule is
    a RobotDescriptionError naming the field and the value."""

    i_motor4: float
    i_tool: float
    m_shaft_upper: float
    l_shaft_upper: float
    m_shaft_lower: float
    l_shaft_lower: float
    h_shaft: float

    family = "four_axis"
    NAMES = FOUR_AXIS_PARAM_NAMES
    UNITS = FOUR_AXIS_UNITS
    KIND = "a four-axis Delta"
    problems = staticmethod(four_axis_problems)

    @staticmethod
    def warnings_of(p: tuple[float, ...]) -> list[str]:
        return params.mass_warnings(tuple(p[:len(params.PARAM_NAMES)]))


def load_four_axis_robot(path) -> FourAxisRobotParams:
    """Read a four-axis Delta's robot file (``family = "four_axis"`` above [params], the
    nineteen fields below it) and validate it; any other family is refused."""
    family, data = params.read_robot_file(path)
    if family != "four_axis":
        raise params.RobotDescriptionError(
            f"{path}: family = {family!r}{' (absent)' if 'family' not in data else ''}: not a "
            'four-axis Delta; its file says family = "four_axis" above [params]')
    return FourAxisRobotParams.from_mapping(data["params"], source=str(path))
