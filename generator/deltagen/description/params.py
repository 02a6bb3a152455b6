"""Robot description: the twelve parameters of a Delta, validated.

The order of the fields is the order of the C struct ``delta_params`` and of
the NumPy ``p`` sequence.  All values are SI: metres, kilograms, kg m^2,
m/s^2; ``r_forearm`` is a ratio.  The file format, every field and every
rule are described in docs/robot-files.md.
"""

from __future__ import annotations

import math
import numbers
import sys
import warnings
from dataclasses import astuple, dataclass, fields
from pathlib import Path
from typing import ClassVar

from ..locations import presets_dir

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the same parser, as the backport package tomli
    import tomli as tomllib

PARAM_NAMES: tuple[str, ...] = (
    "r_a", "r_b", "l_a", "l_b",
    "m_plate", "m_payload", "m_forearm", "m_arm", "m_elbow", "i_motor",
    "r_forearm", "g",
)

PARAM_UNITS: dict[str, str] = {
    "r_a": "m", "r_b": "m", "l_a": "m", "l_b": "m",
    "m_plate": "kg", "m_payload": "kg", "m_forearm": "kg", "m_arm": "kg",
    "m_elbow": "kg", "i_motor": "kg m^2", "r_forearm": "1", "g": "m/s^2",
}

#: ``robots/`` of the repository, or its copy inside an installed wheel.
PRESETS_DIR = presets_dir()


class RobotDescriptionError(ValueError):
    """A robot description names an unknown field, misses one, or breaks a rule."""


class ImplausibleParameterWarning(UserWarning):
    """Valid parameters that are implausible for the robot's size: most likely
    a unit mistake (masses in grams).  A warning, not an error: the numbers
    are usable, just probably not what was meant."""


class CheckedParams:
    """What the parameter dataclasses of every family share (``RobotParams``,
    ``LinearRobotParams``, ``FourAxisRobotParams``): each field becomes a float
    (any real number but bool), every broken rule is a RobotDescriptionError
    naming the field and the value, and implausible values are warned of.

    A subclass is a frozen dataclass and sets ``NAMES`` and ``UNITS`` (the field
    order and units), ``problems`` (p -> sentences, empty if valid), ``warnings_of``
    (p -> sentences for ImplausibleParameterWarning) and ``KIND`` (the family, in
    the unknown-field message).
    """

    NAMES: ClassVar[tuple[str, ...]]
    UNITS: ClassVar[dict[str, str]]
    KIND: ClassVar[str] = "a rotary Delta"

    @staticmethod
    def problems(p: tuple[float, ...]) -> list[str]:
        raise NotImplementedError

    @staticmethod
    def warnings_of(p: tuple[float, ...]) -> list[str]:
        return []

    def __post_init__(self) -> None:
        for f in fields(self):  # type: ignore[arg-type]
            object.__setattr__(self, f.name, as_float(f.name, getattr(self, f.name),
                                                      self.UNITS[f.name]))
        for problem in self.problems(self.as_tuple()):
            raise RobotDescriptionError(problem)
        for message in self.warnings_of(self.as_tuple()):
            warnings.warn(ImplausibleParameterWarning(message), stacklevel=3)

    def as_tuple(self) -> tuple[float, ...]:
        """The parameters in the order of ``NAMES`` (the ``p`` of the kernels)."""
        return tuple(astuple(self))  # type: ignore[call-overload]

    @classmethod
    def from_mapping(cls, values: dict[str, object], source: str = "robot"):
        """Build from a mapping of field names; unknown or missing names are
        errors, and every ImplausibleParameterWarning names ``source``."""
        unknown = sorted(set(values) - set(cls.NAMES))
        if unknown:
            raise RobotDescriptionError(
                f"{source}: unknown field(s) {', '.join(unknown)} for {cls.KIND}; "
                f"known fields are {', '.join(cls.NAMES)}")
        missing = [n for n in cls.NAMES if n not in values]
        if missing:
            raise RobotDescriptionError(f"{source}: missing field(s) {', '.join(missing)} "
                                        "(every field is required)")
        try:
            with warnings.catch_warnings():  # warned below, with the source
                warnings.simplefilter("ignore", ImplausibleParameterWarning)
                robot = cls(**values)  # type: ignore[arg-type]
        except RobotDescriptionError as exc:
            raise RobotDescriptionError(f"{source}: {exc}") from None
        for message in cls.warnings_of(robot.as_tuple()):
            warnings.warn(ImplausibleParameterWarning(f"{source}: {message}"), stacklevel=2)
        return robot


@dataclass(frozen=True)
class RotaryFields:
    """The twelve fields of a rotary Delta, in the order of ``PARAM_NAMES`` (no
    checks: ``RobotParams`` and ``FourAxisRobotParams`` add them)."""

    r_a: float
    r_b: float
    l_a: float
    l_b: float
    m_plate: float
    m_payload: float
    m_forearm: float
    m_arm: float
    m_elbow: float
    i_motor: float
    r_forearm: float
    g: float


@dataclass(frozen=True)
class RobotParams(RotaryFields, CheckedParams):
    """The twelve parameters of a Delta robot (SI units).

    r_a: base radius, origin to each motor axis (m).
    r_b: plate radius, plate centre to each lower joint pair (m).
    l_a: arm length, motor axis to elbow joint pair (m).
    l_b: forearm length, elbow pair to plate pair (m).
    m_plate, m_payload: plate and payload masses (kg).
    m_forearm: one forearm, both rods (kg).  m_arm: one arm as a uniform rod (kg).
    m_elbow: one elbow assembly, a point mass at l_a (kg).
    i_motor: rotor and reflected gear inertia (kg m^2).
    r_forearm: share of the forearm mass lumped at the elbow (Codourey: 2/3).
    g: gravity magnitude (m/s^2), acting along -z.

    Every field is required (no defaults).  A rule broken is a
    RobotDescriptionError; masses implausible for the size (``mass_warnings``)
    are an ImplausibleParameterWarning.
    """

    NAMES = PARAM_NAMES
    UNITS = PARAM_UNITS

    @staticmethod
    def problems(p: tuple[float, ...]) -> list[str]:
        return parameter_problems(p)  # defined below, with the rules

    @staticmethod
    def warnings_of(p: tuple[float, ...]) -> list[str]:
        return mass_warnings(p)


def as_float(name: str, value: object, unit: str) -> float:
    """``value`` as a float: any real number (int, float, NumPy scalar) but bool;
    anything else, or an integer too large for a float, is a RobotDescriptionError
    naming ``name`` and its ``unit``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise RobotDescriptionError(f"{name} = {value!r}: must be a number ({unit})")
    try:
        return float(value)
    except OverflowError:
        raise RobotDescriptionError(
            f"{name} = {_short(value)}: too large for a float ({unit})") from None


def _short(value: object) -> str:
    """A huge integer as its first digits and its length (the repr can be thousands long)."""
    try:
        text = str(value)
    except ValueError:  # beyond Python's int-to-str digit limit
        return "an integer of more than 4300 digits"
    return text if len(text) <= 20 else f"{text[:8]}... ({len(text.lstrip('-'))} digits)"


#: (smallest arm and forearm length, largest magnitude of any length, mass,
#: inertia or g) that the kernels of each floating type accept.  Inside, the
#: powers of a length and of det M that the kernels form, up to those of the
#: derivative kernels, stay normal numbers (tests/test_units.py runs every kernel
#: at both ends); far outside, an RL5 scaled to 1e-70 m got fk plate positions
#: off by 50 % with DELTA_OK.
SCALE_LIMITS = {"double": (1e-15, 1e15), "float": (1e-3, 1e3)}
#: Smallest nonzero mass (kg), inertia (kg m^2) and g (m/s^2) per floating type:
#: each may be 0 or at least this.  Products of such values with the lengths and
#: with each other (m g l_a, m l_a^2 q-dot^2, ...) then stay normal numbers; with
#: masses and g near 1e-200 they underflowed, and the fuzz target found
#: inverse dynamics 6x off with DELTA_OK.  Inertia is a mass times a length
#: squared, g a length per time squared, so a robot in a unit of length as small
#: as SCALE_LIMITS allows still passes.
NONZERO_MINIMUM = {"double": {"mass": 1e-15, "inertia": 1e-30, "g": 1e-15},
                   "float": {"mass": 1e-6, "inertia": 1e-12, "g": 1e-3}}
MASS_FIELDS = ("m_plate", "m_payload", "m_forearm", "m_arm", "m_elbow")


def param_rules(real: str = "double") -> tuple[tuple[str, str, float], ...]:
    """Bound rules on single fields, (field, operator, bound), for the kernels of
    floating type ``real``; a broken rule is DELTA_BAD_INPUT.  Operator "0|>="
    reads "is 0 or >= bound"."""
    small, big = SCALE_LIMITS[real]
    rules: list[tuple[str, str, float]] = []
    for name in ("r_a", "r_b"):
        rules += [(name, ">=", 0.0), (name, "<=", big)]
    for name in ("l_a", "l_b"):
        rules += [(name, ">=", small), (name, "<=", big)]
    least = NONZERO_MINIMUM[real]
    for name in (*MASS_FIELDS, "i_motor", "g"):
        kind = "inertia" if name == "i_motor" else "g" if name == "g" else "mass"
        rules += [(name, "0|>=", least[kind]), (name, "<=", big)]
    return tuple(rules) + (("r_forearm", ">=", 0.0), ("r_forearm", "<=", 1.0))


# The double kernels' rules (C delta_, NumPy), which the Python layer checks too.
PARAM_RULES = param_rules("double")
CLOSING_RULE = "l_a + l_b > |r_a - r_b|"

# Plausible ranges in SI units, checked by the Python layer only (the kernels
# accept any value that passes PARAM_RULES): a value outside is almost always
# a unit mistake, such as millimetres for metres or grams for kilograms.
PLAUSIBLE: dict[str, tuple[float, float, str]] = {
    **{n: (0.0 if n in ("r_a", "r_b") else 1e-4, 10.0,
           "lengths are in metres (millimetres given?)") for n in ("r_a", "r_b", "l_a", "l_b")},
    **{n: (0.0, 1000.0, "masses are in kilograms (grams given?)")
       for n in ("m_plate", "m_payload", "m_forearm", "m_arm", "m_elbow")},
    "i_motor": (0.0, 1000.0, "inertia is in kg m^2 (kg mm^2 or g cm^2 given?)"),
    "g": (0.0, 100.0, "gravity is in m/s^2"),
}

# Rule on the inertias, checked by the kernels (DELTA_BAD_INPUT) and the Python layer:
# the arm inertia about each motor axis, I = i_motor + l_a^2 (m_arm/3 + m_elbow)
# (plus r l_a^2 m_forearm in the lumped model), is positive.  Every other body
# adds a positive semi-definite term, so then M >= I 1 is positive definite at
# every state, type-1 singularities included.  A plate mass alone is not enough:
# M = m_nt J^T J is singular wherever J is (type 1).
INERTIA_FIELDS = ("i_motor", "m_arm", "m_elbow")
INERTIA_RULE = ("i_motor > 0 or m_arm > 0 or m_elbow > 0: the arm inertia about each motor "
                "axis is positive, so the mass matrix is positive definite")

_OPS = {">=": lambda a, b: a >= b, ">": lambda a, b: a > b, "<=": lambda a, b: a <= b,
        "0|>=": lambda a, b: a == 0 or a >= b}
_OP_WORDS = {"0|>=": "0 or >="}


def parameter_problems(p: tuple[float, ...]) -> list[str]:
    """Every rule the parameter tuple breaks, as readable sentences (empty if valid).

    Rules: every value finite, ``PARAM_RULES``, and ``CLOSING_RULE`` (otherwise
    the loops cannot close anywhere), which the kernels check too, and the
    ``INERTIA_RULE``, which the kernels check too, and the ``PLAUSIBLE`` unit
    ranges, which only the Python layer checks.
    """
    v = dict(zip(PARAM_NAMES, p))
    problems = [f"{n} = {x!r}: must be finite" for n, x in v.items() if not math.isfinite(x)]
    if problems:
        return problems
    for name, op, bound in PARAM_RULES:
        if not _OPS[op](v[name], bound):
            problems.append(f"{name} = {v[name]!r} {PARAM_UNITS[name]}: must be "
                            f"{_OP_WORDS.get(op, op)} {bound!r}")
    for name, (lo, hi, hint) in PLAUSIBLE.items():
        if not problems and not lo <= v[name] <= hi:
            problems.append(f"{name} = {v[name]!r} {PARAM_UNITS[name]}: outside the plausible "
                            f"range [{lo!r}, {hi!r}] {PARAM_UNITS[name]}; {hint}")
    if not problems and not v["l_a"] + v["l_b"] > abs(v["r_a"] - v["r_b"]):
        problems.append(
            f"l_a + l_b = {v['l_a'] + v['l_b']!r} m, |r_a - r_b| = "
            f"{abs(v['r_a'] - v['r_b'])!r} m: must have {CLOSING_RULE}, "
            "otherwise the loops cannot close anywhere")
    if not problems and not any(v[n] > 0.0 for n in INERTIA_FIELDS):
        problems.append(f"{', '.join(INERTIA_FIELDS)} are all 0: the rule is {INERTIA_RULE}; "
                        "give the arms a mass or the motors an inertia")
    return problems


#: Density of steel (kg/m^3), the bound of the mass plausibility rule.
STEEL_DENSITY = 7850.0
#: A payload above this multiple of the moving parts' mass is implausible.
PAYLOAD_RATIO = 100.0
_GRAMS = "masses are in kilograms (grams given?)"


def mass_warnings(p: tuple[float, ...]) -> list[str]:
    """Masses implausible for the robot's size, as sentences (empty if plausible).

    Rule 1: the moving parts, m_moving = m_plate + 3 (m_forearm + m_arm + m_elbow)
    (kg), must not outweigh a solid steel cube whose edge is the arm length,
    STEEL_DENSITY * l_a^3 (a density-like ratio m_moving / l_a^3 <= 7850 kg/m^3).
    Arms, forearms and plate are bars and plates far thinner than long; the
    presets' ratio lies between 52 (IRB 360-like) and 250 kg/m^3 (RL5), 31 to
    150 times below the bound, so the same masses in grams (1000 times larger)
    exceed it 6.6 to 32 times over.
    Rule 2: the payload must not exceed PAYLOAD_RATIO times m_moving (when
    m_moving > 0): no Delta lifts a hundred times its own moving mass.
    Lengths in millimetres are caught as errors by the PLAUSIBLE ranges.
    """
    v = dict(zip(PARAM_NAMES, p))
    moving = v["m_plate"] + 3.0 * (v["m_forearm"] + v["m_arm"] + v["m_elbow"])
    cube = STEEL_DENSITY * v["l_a"] ** 3
    found = []
    if moving > cube:
        found.append(f"m_plate + 3 (m_forearm + m_arm + m_elbow) = {moving:.6g} kg of moving "
                     f"parts outweigh a solid steel cube with edge l_a = {v['l_a']:.6g} m "
                     f"({cube:.3g} kg); {_GRAMS}")
    if moving > 0.0 and v["m_payload"] > PAYLOAD_RATIO * moving:
        found.append(f"m_payload = {v['m_payload']:.6g} kg is more than {PAYLOAD_RATIO:g} "
                     f"times the moving parts ({moving:.6g} kg); {_GRAMS}")
    return found


#: Top-level tables of a robot file besides [params]: [limits] (motor torque
#: and speed limits) and [gearbox] (drive compliance) are read by the tools that
#: use them (deltagen.description.limits), not by RobotParams.
OTHER_TABLES = ("limits", "gearbox")


#: Values of a robot file's top-level ``family`` key (absent: "rotary").
FAMILIES = ("rotary", "linear", "four_axis")
#: The loader of each family but the rotary one (load_robot's pointer).
FAMILY_LOADERS = {
    "linear": ("deltagen.description.linear_params.load_linear_robot "
               "(or deltagen.linear_api.LinearDelta.from_file)"),
    "four_axis": ("deltagen.description.four_axis_params.load_four_axis_robot "
                  "(or deltagen.four_axis_api.FourAxisDelta.from_file)"),
}


def load_robot(path: str | Path) -> RobotParams:
    """Read a robot description (TOML: ``name``, table ``[params]``, optional
    tables ``[limits]`` and ``[gearbox]``, which RobotParams ignores) and validate
    it.  A file with ``family = "linear"`` is refused with a pointer to its loader
    (``linear_params.load_linear_robot``)."""
    path = Path(path)
    family, data = read_robot_file(path)
    if family != "rotary":
        raise RobotDescriptionError(
            f"{path}: family = {family!r}: a {family} Delta, not a rotary one; load it with "
            f"{FAMILY_LOADERS[family]}")
    return RobotParams.from_mapping(data["params"], source=str(path))


def read_robot_file(path: str | Path) -> tuple[str, dict]:
    """(family, contents) of a robot file, its layout checked: a table [params],
    only ``name`` and ``family`` above it, ``family`` one of FAMILIES (absent:
    "rotary").  The fields of [params] are the loader's of that family to check."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as exc:
        raise RobotDescriptionError(f"{path}: cannot read robot description: not UTF-8 "
                                    f"text ({exc.reason} at byte {exc.start})") from None
    except (OSError, ValueError) as exc:  # TOMLDecodeError is a ValueError
        raise RobotDescriptionError(f"{path}: cannot read robot description: {exc}") from None
    if "params" not in data or not isinstance(data["params"], dict):
        raise RobotDescriptionError(f"{path}: missing table [params]")
    stray = sorted(set(data) - {"name", "family", "params", *OTHER_TABLES})
    if stray:
        raise RobotDescriptionError(
            f"{path}: top-level key(s) {', '.join(stray)} outside the table [params]; "
            "parameters belong below [params], only 'name' and 'family' may stand above it "
            f"(other tables: {', '.join(f'[{t}]' for t in OTHER_TABLES)})")
    family = data.get("family", "rotary")
    if family not in FAMILIES:
        raise RobotDescriptionError(f"{path}: family = {family!r}: must be one of "
                                    f"{', '.join(map(repr, FAMILIES))} (absent: 'rotary')")
    if "name" in data and not isinstance(data["name"], str):
        raise RobotDescriptionError(f"{path}: name = {data['name']!r} must be a string")
    for table in OTHER_TABLES:
        if table in data and not isinstance(data[table], dict):
            raise RobotDescriptionError(f"{path}: {table} = {data[table]!r} must be a table "
                                        f"[{table}]")
    return family, data


def preset_family(path: Path) -> str:
    """The family of the preset file ``path`` ("rotary" when it names none)."""
    return read_robot_file(path)[0]


def preset_names(family: str = "rotary") -> list[str]:
    """The presets of ``family``: stems of the ``robots/*.toml`` of that family, sorted."""
    return sorted(q.stem for q in PRESETS_DIR.glob("*.toml") if preset_family(q) == family)


def preset_path(name: str, family: str = "rotary") -> Path:
    """Path of the preset ``robots/NAME.toml`` of ``family``.  NAME is a name of
    ``preset_names(family)``, never a path; anything else is an error that lists
    them (and says so when NAME is a preset of another family)."""
    known = preset_names(family)
    if name not in known:
        hint = (" (a preset is a name, not a path: give a robot file with --robot FILE)"
                if any(c in str(name) for c in "/\\.") else "")
        other = PRESETS_DIR / f"{name}.toml"
        if not hint and other.is_file():
            hint = f" among the {family} Deltas (it is a {preset_family(other)} Delta's)"
        raise RobotDescriptionError(
            f"unknown preset {name!r}{hint}; known "
            f"{'presets' if family == 'rotary' else family + ' presets'}: {', '.join(known)}")
    return PRESETS_DIR / f"{name}.toml"


def load_preset(name: str) -> RobotParams:
    """Load the preset ``robots/NAME.toml``."""
    return load_robot(preset_path(name))
