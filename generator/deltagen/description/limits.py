"""Motor limits of a robot, read from the ``[limits]`` table of its robot file,
and the feasibility check of a joint trajectory against them; the gearbox
compliance of the optional ``[gearbox]`` table.

Table ``[limits]`` (all three keys required):

    tau_max = [t1, t2, t3]   # N m per motor, at the joint, the model's tau
    qd_max  = [w1, w2, w3]   # rad/s per joint
    source  = "..."          # the standing of the numbers: datasheet or assumption

A trajectory is feasible when |tau_i(t)| <= tau_max_i and |qd_i(t)| <= qd_max_i
at every sample; ``violations`` says by how much and where it is not.
"""

from __future__ import annotations

import math
import numbers
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .params import RobotDescriptionError

if sys.version_info >= (3, 11):
    import tomllib
else:  # Python 3.10: the same parser, as the backport package tomli
    import tomli as tomllib

LIMIT_KEYS = ("tau_max", "qd_max", "source")
LIMIT_UNITS = {"tau_max": "N m", "qd_max": "rad/s"}


@dataclass(frozen=True)
class MotorLimits:
    """Per-joint limits: tau_max (N m, 3), qd_max (rad/s, 3), both > 0 and finite;
    source: where the numbers come from (a datasheet, or 'ASSUMED ...')."""

    tau_max: tuple[float, float, float]
    qd_max: tuple[float, float, float]
    source: str = ""

    def __post_init__(self) -> None:
        for name in ("tau_max", "qd_max"):
            object.__setattr__(self, name, _triple(name, getattr(self, name)))
        if not isinstance(self.source, str):
            raise RobotDescriptionError(f"source = {self.source!r}: must be a string")

    def scaled(self, factor: float) -> "MotorLimits":
        """Both limits times ``factor`` (a margin: 0.95 keeps 5 % in reserve)."""
        return MotorLimits(tuple(factor * v for v in self.tau_max),  # type: ignore[arg-type]
                           tuple(factor * v for v in self.qd_max),  # type: ignore[arg-type]
                           self.source)


def _triple(name: str, value: object) -> tuple[float, float, float]:
    unit = LIMIT_UNITS[name]
    if (not isinstance(value, (list, tuple)) or len(value) != 3
            or any(isinstance(v, bool) or not isinstance(v, numbers.Real) for v in value)):
        raise RobotDescriptionError(f"{name} = {value!r}: must be three numbers ({unit}), "
                                    "one per motor")
    out = tuple(float(v) for v in value)
    bad = [v for v in out if not (math.isfinite(v) and v > 0.0)]
    if bad:
        raise RobotDescriptionError(f"{name} = {list(out)!r} {unit}: every entry must be "
                                    "finite and > 0")
    return out  # type: ignore[return-value]


def limits_from_mapping(values: object, source: str) -> MotorLimits:
    """The limits of a ``[limits]`` table; unknown or missing keys named."""
    if not isinstance(values, dict):
        raise RobotDescriptionError(f"{source}: [limits] must be a table")
    unknown = sorted(set(values) - set(LIMIT_KEYS))
    if unknown:
        raise RobotDescriptionError(f"{source}: unknown key(s) {', '.join(unknown)} in "
                                    f"[limits]; known keys are {', '.join(LIMIT_KEYS)}")
    missing = [k for k in LIMIT_KEYS if k not in values]
    if missing:
        raise RobotDescriptionError(f"{source}: missing key(s) {', '.join(missing)} in "
                                    "[limits] (tau_max in N m and qd_max in rad/s per motor, "
                                    "and source, the standing of the numbers)")
    try:
        return MotorLimits(values["tau_max"], values["qd_max"], values["source"])
    except RobotDescriptionError as exc:
        raise RobotDescriptionError(f"{source}: [limits] {exc}") from None


def load_limits(path: str | Path) -> MotorLimits:
    """The ``[limits]`` table of a robot file; a missing table is an error that
    names the keys the commands need."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise RobotDescriptionError(f"{path}: cannot read robot description: {exc}") from None
    if "limits" not in data:
        raise RobotDescriptionError(
            f"{path}: no [limits] table: this command needs the motor limits tau_max "
            "(N m per motor) and qd_max (rad/s per joint), and their source")
    return limits_from_mapping(data["limits"], str(path))


@dataclass(frozen=True)
class Excess:
    """The worst excess of one limit: quantity ('tau' or 'qd'), joint (1-3), time t
    (s), value, limit and ratio |value| / limit (> 1 when exceeded), and the share of
    samples over the limit."""

    quantity: str
    joint: int
    t: float
    value: float
    limit: float
    ratio: float
    share: float

    def sentence(self) -> str:
        unit = LIMIT_UNITS[f"{self.quantity}_max"]
        return (f"|{self.quantity}_{self.joint}| reaches {abs(self.value):.4g} {unit} at "
                f"t = {self.t:.4f} s, {100 * (self.ratio - 1):.1f} % over {self.quantity}_max "
                f"= {self.limit:.4g} {unit} ({100 * self.share:.1f} % of the samples over)")


def violations(limits: MotorLimits, t, qd, tau, tolerance: float = 0.0) -> list[Excess]:
    """Every (quantity, joint) whose peak |value| exceeds (1 + tolerance) x its limit.

    t: (N,) s; qd, tau: (..., N, 3) (leading axes, e.g. several controllers, are
    searched too); None skips a quantity.  A non-finite sample counts as exceeded.
    """
    t = np.asarray(t, dtype=float)
    found = []
    for name, values, lim in (("tau", tau, limits.tau_max), ("qd", qd, limits.qd_max)):
        if values is None:
            continue
        v = np.asarray(values, dtype=float).reshape(-1, t.size, 3)
        mag = np.where(np.isfinite(v), np.abs(v), np.inf)
        for j in range(3):
            ratio = mag[..., j] / lim[j]
            if np.max(ratio) > 1.0 + tolerance:
                b, k = np.unravel_index(int(np.argmax(ratio)), ratio.shape)
                found.append(Excess(name, j + 1, float(t[k]), float(v[b, k, j]), lim[j],
                                    float(ratio[b, k]), float(np.mean(ratio > 1.0))))
    return found


def feasibility_report(what: str, limits: MotorLimits, t, qd, tau) -> str:
    """'' when ``what`` holds the limits, else a paragraph naming every excess."""
    found = violations(limits, t, qd, tau)
    if not found:
        return ""
    return (f"warning: {what} exceeds the motor limits ({limits.source or 'no source given'}):"
            "\n" + "\n".join(f"  {e.sentence()}" for e in found))


GEARBOX_KEYS = ("stiffness", "damping", "source")


@dataclass(frozen=True)
class GearboxCompliance:
    """Per-joint gearbox compliance of the two-mass drive model (control/plant.py):
    stiffness k (N m/rad, 3, finite and > 0) and damping d (N m s/rad, 3, finite
    and >= 0) of the spring-damper between the motor side (rotor and gear, the
    model's i_motor) and the arm, both at the joint (after the gear ratio);
    source: where the numbers come from (a datasheet, or 'ASSUMED ...')."""

    stiffness: tuple[float, float, float]
    damping: tuple[float, float, float] = (0.0, 0.0, 0.0)
    source: str = ""

    def __post_init__(self) -> None:
        for name, unit, low in (("stiffness", "N m/rad", 0.0), ("damping", "N m s/rad", None)):
            value = getattr(self, name)
            if (not isinstance(value, (list, tuple)) or len(value) != 3
                    or any(isinstance(v, bool) or not isinstance(v, numbers.Real) for v in value)):
                raise RobotDescriptionError(f"{name} = {value!r}: must be three numbers "
                                            f"({unit}), one per joint")
            out = tuple(float(v) for v in value)
            if not all(math.isfinite(v) and (v > 0.0 if low is not None else v >= 0.0)
                       for v in out):
                rule = "> 0" if low is not None else ">= 0"
                raise RobotDescriptionError(f"{name} = {list(out)!r} {unit}: every entry "
                                            f"must be finite and {rule}")
            object.__setattr__(self, name, out)
        if not isinstance(self.source, str):
            raise RobotDescriptionError(f"source = {self.source!r}: must be a string")


def gearbox_from_mapping(values: object, source: str) -> GearboxCompliance:
    """The compliance of a ``[gearbox]`` table; unknown or missing keys named."""
    if not isinstance(values, dict):
        raise RobotDescriptionError(f"{source}: [gearbox] must be a table")
    unknown = sorted(set(values) - set(GEARBOX_KEYS))
    if unknown:
        raise RobotDescriptionError(f"{source}: unknown key(s) {', '.join(unknown)} in "
                                    f"[gearbox]; known keys are {', '.join(GEARBOX_KEYS)}")
    missing = [k for k in GEARBOX_KEYS if k not in values]
    if missing:
        raise RobotDescriptionError(f"{source}: missing key(s) {', '.join(missing)} in "
                                    "[gearbox] (stiffness in N m/rad and damping in N m s/rad "
                                    "per joint, and source, the standing of the numbers)")
    try:
        return GearboxCompliance(values["stiffness"], values["damping"], values["source"])
    except RobotDescriptionError as exc:
        raise RobotDescriptionError(f"{source}: [gearbox] {exc}") from None


def load_gearbox(path: str | Path) -> GearboxCompliance:
    """The ``[gearbox]`` table of a robot file; a missing table is an error that
    names the keys."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise RobotDescriptionError(f"{path}: cannot read robot description: {exc}") from None
    if "gearbox" not in data:
        raise RobotDescriptionError(
            f"{path}: no [gearbox] table: the compliant drive needs stiffness (N m/rad per "
            "joint), damping (N m s/rad per joint) and their source")
    return gearbox_from_mapping(data["gearbox"], str(path))
