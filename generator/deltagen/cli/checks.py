"""Validation of command-line values: every error names the option and the value.

The bounds keep a command from running for hours or exhausting memory on a
typing slip; they lie far above anything the documentation, the Makefile or the
tests use (the documented runs take 1600 and 2400 control steps, grids of 41
and 26 points).
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..description.params import PARAM_NAMES, RobotDescriptionError, RobotParams

#: Most control steps of one simulated run (100 s at 1 kHz, about 5 min of CPU).
MAX_STEPS = 100_000
#: Grid points per axis: ``workspace`` samples GRID^3 points, ``figure mass-matrix`` GRID^2.
WORKSPACE_GRID = (3, 151)
MASS_MATRIX_GRID = (2, 1001)
#: Options that take a path or a name, where an empty string is a slip, not a default.
NONEMPTY = ("robot", "preset", "out", "models", "kernels", "opt", "figure")


def count(option: str, value: int, lo: int, hi: int | None = None) -> int:
    """``value`` if lo <= value <= hi (hi None: no upper bound), else ValueError."""
    if value < lo or (hi is not None and value > hi):
        allowed = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise ValueError(f"{option} = {value!r}: must be an integer {allowed}")
    return value


def positive(option: str, value: float, unit: str) -> float:
    """``value`` if finite and > 0, else ValueError."""
    if not (math.isfinite(value) and value > 0.0):
        raise ValueError(f"{option} = {value!r} {unit}: must be finite and > 0")
    return value


def steps(what: str, n: float) -> int:
    """The number of control steps ``n`` of a run, at most ``MAX_STEPS``."""
    if not n <= MAX_STEPS:
        raise ValueError(f"{what}: {n:.4g} control steps, more than the limit of "
                         f"{MAX_STEPS} (100 s at 1 kHz)")
    return int(round(n))


#: Largest magnitude accepted per numeric option of ``simulate`` and ``figure``:
#: far beyond any useful setting, below where the simulation's arithmetic overflows.
MAGNITUDES = {"omega": (1e5, "rad/s"), "zeta": (1e3, "1"), "noise": (1.0, "rad"),
              "kp": (1e6, "1/s"), "ki": (1e9, "1/s^2"), "payload_error": (1e3, "kg"),
              "phase_shift": (1.0, "s"), "motor_lag": (1.0, "s"), "tau_max": (1e9, "N m"),
              "conveyor_speed": (100.0, "m/s")}
TRIPLES = {"dc": 1e3, "offset": 1e3}


def magnitudes(args) -> None:
    """Every option of ``MAGNITUDES`` and ``TRIPLES`` that ``args`` has, finite values
    within their bound (non-finite values are the other checks' business)."""
    for name, (hi, unit) in MAGNITUDES.items():
        value = getattr(args, name, None)
        if isinstance(value, float) and math.isfinite(value) and abs(value) > hi:
            raise ValueError(f"--{name.replace('_', '-')} = {value!r} {unit}: "
                             f"magnitude above the limit of {hi:g} {unit}")
    for name, hi in TRIPLES.items():
        text = getattr(args, name, None)
        if not isinstance(text, str):
            continue
        for part in text.split(","):
            try:
                v = float(part)
            except ValueError:
                continue   # the option's own parser names the malformed value
            if math.isfinite(v) and abs(v) > hi:
                raise ValueError(f"--{name} = {text!r}: entry {part.strip()} above the "
                                 f"limit of {hi:g} in magnitude")


def model_names(option: str, text: str, known) -> tuple[str, ...]:
    """The comma-separated model names of ``text``, each one of ``known``, at least one."""
    models = tuple(m.strip() for m in text.split(",") if m.strip())
    unknown = [m for m in models if m not in known]
    if unknown or not models:
        raise ValueError(f"{option} = {text!r}: "
                         + (f"unknown model(s) {', '.join(unknown)}; " if unknown else "no model; ")
                         + f"known models: {', '.join(known)}")
    return models


def flag(dest: str) -> str:
    """The command-line spelling of the option stored as ``dest``."""
    return "--" + dest.replace("_", "-")


def given(args) -> frozenset[str]:
    """The options given on the command line (``cli.given_options``), by destination."""
    return getattr(args, "given", frozenset())


def exclusive(args, dests: tuple[str, ...], why: str) -> None:
    """At most one of the options ``dests`` given."""
    both = [flag(d) for d in dests if d in given(args)]
    if len(both) > 1:
        raise ValueError(f"{' and '.join(both)} both given: {why}; give one")


def unused(args, dests, why: str) -> None:
    """None of the options ``dests`` given: ``why`` says why they would change nothing."""
    named = [flag(d) for d in dests if d in given(args)]
    if named:
        raise ValueError(f"{', '.join(named)}: {why}")


def nonempty(args) -> None:
    """No option of ``NONEMPTY`` given as an empty string."""
    for name in NONEMPTY:
        if getattr(args, name, None) == "":
            raise ValueError(f"--{name} = '': empty; give a value or leave the option out")


def at_least(option: str, value: float, lo: float, unit: str) -> None:
    """``value`` finite and >= lo, else ValueError naming the option."""
    if not (np.isfinite(value) and value >= lo):
        raise ValueError(f"{option} = {value!r} {unit}: must be finite and >= {lo:g}")


def triple(text: str, what: str) -> tuple[float, float, float]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3 or not np.all(np.isfinite(values)):
        raise ValueError(f"{what} = {text!r}: expected three comma-separated numbers")
    return values  # type: ignore[return-value]


def scaled_robot(robot: RobotParams, spec: str) -> RobotParams:
    """The robot with fields scaled: spec 'l_a=1.08,l_b=0.95' (factors, each finite
    and > 0, each field once, none that is 0 on this robot: a factor of 0 m is 0)."""
    if not spec:
        return robot
    changes = {}
    for item in spec.split(","):
        name, _, factor = (t.strip() for t in item.partition("="))
        if name not in PARAM_NAMES:
            raise ValueError(f"--param-error = {spec!r}: unknown field {name!r}; fields are "
                             f"{', '.join(PARAM_NAMES)}")
        if name in changes:
            raise ValueError(f"--param-error = {spec!r}: {name} given twice")
        try:
            value = float(factor)
        except ValueError:
            raise ValueError(f"--param-error = {spec!r}: factor of {name} {factor!r} is not "
                             "a number") from None
        if not (np.isfinite(value) and value > 0.0):
            raise ValueError(f"--param-error = {spec!r}: factor of {name} {value!r} must be "
                             "finite and > 0")
        if getattr(robot, name) == 0.0:
            hint = "; for an unknown payload use --payload-error" if name == "m_payload" else ""
            raise ValueError(f"--param-error = {spec!r}: {name} is 0 on this robot, a factor "
                             f"changes nothing{hint}")
        changes[name] = value * getattr(robot, name)
    try:
        return replace(robot, **changes)
    except RobotDescriptionError as exc:
        raise ValueError(f"--param-error = {spec!r}: the estimated robot is invalid: "
                         f"{exc}") from None


#: The robot of every command that takes --preset, when none is given.
DEFAULT_PRESET = "autonox_rl5"
#: The folder every command writes into without --out (in the current directory).
DEFAULT_OUT = "deltagen-out"
OUTPUT_RULE = (f"Output: without --out a command writes into ./{DEFAULT_OUT}/ (created in the "
               "current directory when missing, the only folder deltagen creates); --out is "
               "a file (a path with a suffix, in an existing folder) or an existing directory, "
               "into which the command writes its default file names. See docs/cli.md.")


def _default_dir() -> Path:
    path = Path(DEFAULT_OUT)
    path.mkdir(exist_ok=True)
    return path


def out_file(option: str, out: str | None, default_name: str, suffixes: tuple[str, ...]
             ) -> Path:
    """Where a command that writes one file (``default_name``) puts it: ./deltagen-out/
    without ``out``, inside ``out`` when it is a directory, else ``out`` itself, a
    file name ending in one of ``suffixes`` in an existing folder."""
    if out is None:
        return _default_dir() / default_name
    path = Path(out)
    if path.is_dir():
        return path / default_name
    ends = " or ".join(suffixes)
    if not path.suffix:
        raise ValueError(f"{option} = {out!r}: no such directory (deltagen creates none: "
                         f"make it first) and not a file name ending in {ends}")
    if path.suffix.lower() not in suffixes:
        raise ValueError(f"{option} = {out!r}: must be a file ending in {ends} or an "
                         "existing directory")
    if not path.parent.is_dir():
        raise ValueError(f"{option} = {out!r}: folder {str(path.parent)!r} does not exist "
                         "(deltagen creates none: make it first)")
    return path


def out_dir(option: str, out: str | None, what: str) -> Path:
    """Where a command that writes several files (``what``) puts them: ./deltagen-out/
    without ``out``, else ``out``, an existing directory."""
    if out is None:
        return _default_dir()
    path = Path(out)
    if path.is_dir():
        return path
    if path.suffix:
        raise ValueError(f"{option} = {out!r}: this command writes {what}, so --out must be "
                         "an existing directory, not a file name")
    raise ValueError(f"{option} = {out!r}: no such directory (deltagen creates none: make "
                     "it first)")
