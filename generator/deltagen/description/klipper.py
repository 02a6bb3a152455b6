"""A Klipper linear delta printer as a linear Delta of deltagen: geometry and mapping.

Klipper (klippy/kinematics/delta.py) describes a linear delta by
``delta_radius`` R (mm, [printer]), the horizontal distance from the
toolhead's point to each tower's carriage joints at the centre, one
``arm_length`` L_k per tower (mm, [stepper_a]; [stepper_b] and [stepper_c]
default to it) and one ``angle`` theta_k per tower (degrees from +x,
counter-clockwise; defaults A 210, B 330, C 90).  The tower k stands at
t_k = R (cos theta_k, sin theta_k) and its stepper position (the carriage
height, mm) is

    s_k = z + sqrt(L_k^2 - |t_k - (x, y)|^2),

the same equation as the linear Delta's inverse kinematics
q_i = z + sqrt(L_B^2 - d_i^2) with R_A - R_B = R and L_B = L_k.

The mapping (``TowerMap``), for towers 120 degrees apart with equal arms:

* chain i is tower A, B, C (stepper_a, _b, _c) for i = 1, 2, 3: both run
  counter-clockwise (Klipper's towers must: its trilateration finds the
  toolhead above the carriages otherwise, so clockwise towers are refused);
* the model's frame is Klipper's turned about z by theta_A (its +x points at
  tower A), lengths in metres: X = Rz(-theta_A) X_klipper / 1000;
* q_i = s_k / 1000 for the tower k of chain i: no offset, once the model's
  z = 0 plane is put h above Klipper's z = 0 (the bed), h being the height of
  the effector's joint plane above the nozzle tip.  Klipper has no h: it
  shifts nozzle and carriages alike, and its position_endstop absorbs it.
  At the endstops the carriages are at s_k = position_endstop_k +
  sqrt(L_k^2 - R^2).
* r_a = R / 1000 and r_b = 0: Klipper gives only the difference, and the
  plate only translates, so only r_a - r_b enters the model.

Towers not 120 degrees apart or arms of different lengths (what DELTA_CALIBRATE
leaves) do not fit a model with symmetric towers and equal arms:
``tower_map`` refuses them, naming the option and its value, unless asked to
``symmetrize``; then the towers become the symmetric set nearest to them
(chain 1 at the circular mean of theta_k - 120 (k - 1) degrees, Klipper's
radius) with the mean arm, and ``TowerMap`` states how far that moves the
toolhead and the carriage heights over the print area.  Deviations beyond
``MAX_ANGLE_DEVIATION_DEG`` or ``MAX_ARM_SPREAD`` are refused either way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .klipper_cfg import KlipperConfigError, Sections, Value, read_config

#: Klipper's millimetres per metre of the model.
MM_PER_M = 1000.0
TOWERS = ("a", "b", "c")
DEFAULT_ANGLES_DEG = (210.0, 330.0, 90.0)
#: Deviations below Klipper's own precision (SAVE_CONFIG prints 6 decimals) are none.
EXACT_ANGLE_DEG = 1e-6
EXACT_ARM_MM = 1e-6
#: Beyond these, towers are no calibration residue but another machine: refused always.
MAX_ANGLE_DEVIATION_DEG = 2.0
MAX_ARM_SPREAD = 0.01
#: Klipper's print area ends where a tower moves 4 * SLOW_RATIO = 12 times as fast as
#: the toolhead (klippy/kinematics/delta.py, max_xy2).
SLOW_RATIO_LIMIT = 12.0


@dataclass(frozen=True)
class KlipperDelta:
    """A Klipper linear delta in Klipper's frame and units (mm, degrees), towers A, B, C.

    print_radius: Klipper's print_radius (default delta_radius).  position_endstops:
    nozzle height at the endstops, per tower.  rotation_distances: mm of carriage
    travel per turn of the motor (rotation_distance / gear ratio), or None.
    origins: (option, where its value came from), for the robot file's comments.
    minimum_z: Klipper's minimum_z_position (default 0); the print volume's top is
    the lowest position_endstop.
    """

    delta_radius: float
    arm_lengths: tuple[float, float, float]
    angles: tuple[float, float, float]
    print_radius: float
    position_endstops: tuple[float, float, float]
    rotation_distances: tuple[float | None, float | None, float | None]
    origins: tuple[tuple[str, str], ...]
    minimum_z: float = 0.0

    def towers_mm(self) -> np.ndarray:
        """Tower positions t_k (3, 2) in Klipper's frame, mm."""
        a = np.radians(self.angles)
        return self.delta_radius * np.stack([np.cos(a), np.sin(a)], axis=-1)

    def build_radius(self) -> float:
        """Radius (mm) of Klipper's print area: print_radius, capped where an arm
        would lie flat (min L_k - R) and where a tower would move more than
        ``SLOW_RATIO_LIMIT`` times as fast as the toolhead (Klipper's limit, without
        its half-step correction of a few micrometres)."""
        arm = min(self.arm_lengths)
        ratio = SLOW_RATIO_LIMIT
        steep = ratio * arm / math.sqrt(ratio ** 2 + 1.0) - self.delta_radius
        return min(self.print_radius, arm - self.delta_radius, steep)


def _option(sections: Sections, section: str, option: str) -> Value | None:
    return sections.get(section, {}).get(option)


def _number(sections: Sections, section: str, option: str, unit: str,
            default: float | None = None, above: float | None = None) -> float:
    """The option as a finite float (Klipper's getfloat), > ``above`` if given."""
    value = _option(sections, section, option)
    if value is None:
        if default is None:
            raise KlipperConfigError(f"[{section}] {option}: missing (required for "
                                     "kinematics: delta)")
        return default
    try:
        number = float(value.text)
    except ValueError:
        number = math.nan
    if not math.isfinite(number):
        raise KlipperConfigError(f"[{section}] {option} = {value.text!r} ({value.origin}): "
                                 f"must be a finite number ({unit})")
    if above is not None and not number > above:
        raise KlipperConfigError(f"[{section}] {option} = {value.text} {unit} "
                                 f"({value.origin}): must be above {above:g} {unit}")
    return number


def _rotation_distance(sections: Sections, section: str) -> float | None:
    """Carriage travel per motor turn (mm): rotation_distance over the gear ratio."""
    if _option(sections, section, "rotation_distance") is None:
        return None
    distance = _number(sections, section, "rotation_distance", "mm", above=0.0)
    ratio = 1.0
    gears = _option(sections, section, "gear_ratio")
    for pair in (gears.text.split(",") if gears is not None and gears.text else []):
        try:
            num, den = (float(v) for v in pair.split(":"))
        except ValueError:
            num = den = math.nan
        if not (math.isfinite(num) and math.isfinite(den) and num > 0 and den > 0):
            raise KlipperConfigError(f"[{section}] gear_ratio = {gears.text!r} "
                                     f"({gears.origin}): must be pairs A:B of positive numbers")
        ratio *= num / den
    return distance / ratio


def _check_kinematics(sections: Sections) -> None:
    if "printer" not in sections:
        raise KlipperConfigError("no [printer] section: not a Klipper printer configuration")
    kin = _option(sections, "printer", "kinematics")
    if kin is None:
        raise KlipperConfigError("[printer] kinematics: missing")
    if kin.text != "delta":
        hint = {"rotary_delta": "; a rotary delta is deltagen's rotary Delta (robot files "
                                "with l_a), not imported from Klipper"}.get(kin.text, "")
        raise KlipperConfigError(f"[printer] kinematics = {kin.text!r} ({kin.origin}): "
                                 f"import-klipper reads linear deltas, kinematics: delta{hint}")
    legacy = _option(sections, "printer", "delta_arm_length")
    if legacy is not None:
        raise KlipperConfigError(
            f"[printer] delta_arm_length = {legacy.text} ({legacy.origin}): Klipper reads the "
            "arm length from [stepper_a] arm_length (since 2017); move it there")
    for tower in TOWERS:
        if f"stepper_{tower}" not in sections:
            raise KlipperConfigError(f"no [stepper_{tower}] section (kinematics: delta needs "
                                     "stepper_a, stepper_b and stepper_c)")


def klipper_delta(sections: Sections) -> KlipperDelta:
    """The delta geometry of a configuration read by ``read_config``, with Klipper's
    defaults and rules (arm_length above delta_radius); KlipperConfigError naming
    the option and value otherwise."""
    _check_kinematics(sections)
    radius = _number(sections, "printer", "delta_radius", "mm", above=0.0)
    print_radius = _number(sections, "printer", "print_radius", "mm", radius, above=0.0)
    arm_a = _number(sections, "stepper_a", "arm_length", "mm", above=radius)
    arms = tuple(_number(sections, f"stepper_{t}", "arm_length", "mm", arm_a, above=radius)
                 for t in TOWERS)
    angles = tuple(_number(sections, f"stepper_{t}", "angle", "deg", default)
                   for t, default in zip(TOWERS, DEFAULT_ANGLES_DEG))
    endstop_a = _number(sections, "stepper_a", "position_endstop", "mm")
    endstops = tuple(_number(sections, f"stepper_{t}", "position_endstop", "mm", endstop_a)
                     for t in TOWERS)
    rotations = tuple(_rotation_distance(sections, f"stepper_{t}") for t in TOWERS)
    names = [("printer", "delta_radius"), ("printer", "print_radius")] + [
        (f"stepper_{t}", o) for t in TOWERS for o in ("arm_length", "angle", "position_endstop")]
    origins = tuple((f"[{s}] {o}", v.origin) for s, o in names
                    if (v := _option(sections, s, o)) is not None)
    lowest = _number(sections, "printer", "minimum_z_position", "mm", 0.0)
    if not lowest < min(endstops):
        raise KlipperConfigError(f"[printer] minimum_z_position = {lowest:g} mm: must be below "
                                 f"the lowest position_endstop ({min(endstops):g} mm)")
    return KlipperDelta(radius, arms, angles, print_radius, endstops, rotations, origins,
                        lowest)


def load_klipper_delta(path) -> KlipperDelta:
    """``klipper_delta(read_config(path))``."""
    return klipper_delta(read_config(path))


def _wrap_deg(a: float) -> float:
    """a in (-180, 180] degrees."""
    return 180.0 - (180.0 - a) % 360.0


@dataclass(frozen=True)
class TowerMap:
    """How a Klipper delta becomes the linear Delta (see the module docstring).

    rotation_deg: the Klipper angle of the model's +x axis (theta_A when exact).
    chains: chains[i] is the Klipper tower (0 A, 1 B, 2 C) of the model's chain i+1.
    delta_radius, arm_length (mm): the symmetric model's R_A - R_B and L_B.
    angle_deviations_deg, arm_deviations_mm: Klipper's towers minus the model's,
    per chain.  worst_height_error_mm, worst_position_error_mm: the largest
    carriage-height and toolhead-position differences between Klipper's towers
    and the model's over the print area (``symmetrized_errors``; 0 when exact).
    """

    rotation_deg: float
    chains: tuple[int, int, int]
    delta_radius: float
    arm_length: float
    angle_deviations_deg: tuple[float, float, float]
    arm_deviations_mm: tuple[float, float, float]
    worst_height_error_mm: float
    worst_position_error_mm: float

    @property
    def exact(self) -> bool:
        return self.worst_height_error_mm == 0.0 and self.worst_position_error_mm == 0.0

    def model_position(self, x_klipper_mm) -> np.ndarray:
        """Plate position X (..., 3) in m, in the model's frame, of Klipper's toolhead
        position (..., 3) in mm."""
        x = np.asarray(x_klipper_mm, dtype=float)
        c, s = math.cos(math.radians(self.rotation_deg)), math.sin(math.radians(self.rotation_deg))
        return np.stack([c * x[..., 0] + s * x[..., 1], -s * x[..., 0] + c * x[..., 1],
                         x[..., 2]], axis=-1) / MM_PER_M

    def klipper_position(self, x_model_m) -> np.ndarray:
        """Klipper's toolhead position (..., 3) in mm of the model's X (..., 3) in m."""
        x = np.asarray(x_model_m, dtype=float) * MM_PER_M
        c, s = math.cos(math.radians(self.rotation_deg)), math.sin(math.radians(self.rotation_deg))
        return np.stack([c * x[..., 0] - s * x[..., 1], s * x[..., 0] + c * x[..., 1],
                         x[..., 2]], axis=-1)

    def model_q(self, steppers_mm) -> np.ndarray:
        """q (..., 3) in m of Klipper's stepper positions (..., 3) of towers A, B, C in mm."""
        return np.asarray(steppers_mm, dtype=float)[..., list(self.chains)] / MM_PER_M

    def klipper_steppers(self, q_m) -> np.ndarray:
        """Stepper positions (..., 3) of towers A, B, C in mm of the model's q (..., 3) in m."""
        q = np.asarray(q_m, dtype=float) * MM_PER_M
        return q[..., list(np.argsort(self.chains))]


def _chains(angles) -> tuple[int, int, int]:
    """Tower A, then the other two in counter-clockwise order from it."""
    ahead = sorted((1, 2), key=lambda k: (angles[k] - angles[0]) % 360.0)
    return (0, ahead[0], ahead[1])


def _check_counter_clockwise(delta: KlipperDelta, chains) -> None:
    """Towers A, B, C must run counter-clockwise: Klipper's forward kinematics
    (trilateration of A, B, C, the root along -(AB x AC)) finds the toolhead above
    the carriages otherwise, so no printer runs such a configuration."""
    if chains != (0, 1, 2):
        raise KlipperConfigError(
            f"[stepper_b] angle = {delta.angles[1]:g} deg, [stepper_c] angle = "
            f"{delta.angles[2]:g} deg: towers A, B, C run clockwise (A at "
            f"{delta.angles[0]:g} deg); Klipper's forward kinematics then puts the toolhead "
            "above the carriages, so this is no working configuration: Klipper's towers "
            "run counter-clockwise (defaults A 210, B 330, C 90 deg)")


def _fit(delta: KlipperDelta, chains) -> tuple[float, tuple[float, ...]]:
    """Circular mean theta_0 of theta_chain(i) - 120 i (deg) and the deviations from it."""
    offsets = [math.radians(delta.angles[k] - 120.0 * i) for i, k in enumerate(chains)]
    mean = math.degrees(math.atan2(sum(map(math.sin, offsets)), sum(map(math.cos, offsets))))
    devs = tuple(_wrap_deg(delta.angles[k] - 120.0 * i - mean) for i, k in enumerate(chains))
    return mean % 360.0, devs


def _print_area(radius: float, rings: int, spokes: int) -> np.ndarray:
    """A polar grid (n, 2) of the disc of ``radius`` (mm), its rim included."""
    r = np.linspace(0.0, radius, rings)[:, None]
    a = np.linspace(0.0, 2.0 * np.pi, spokes, endpoint=False)[None, :]
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=-1).reshape(-1, 2)


def _lower_intersection(centres: np.ndarray, arm: float) -> np.ndarray:
    """The lower of the two points (n, 3) at distance ``arm`` from the three sphere
    centres (n, 3, 3): in the frame ex along c2 - c1, ey in the plane of the
    three, ez = ex x ey, the point c1 + u ex + v ey + w ez with
    u = d / 2, v = (i^2 + j^2 - 2 u i) / (2 j), w = -+sqrt(arm^2 - u^2 - v^2)."""
    c1, c21, c31 = centres[:, 0], centres[:, 1] - centres[:, 0], centres[:, 2] - centres[:, 0]
    d = np.linalg.norm(c21, axis=-1)
    ex = c21 / d[:, None]
    i = np.sum(ex * c31, axis=-1)
    ey = c31 - i[:, None] * ex
    j = np.linalg.norm(ey, axis=-1)
    ey /= j[:, None]
    ez = np.cross(ex, ey)
    u = d / 2.0
    v = (i ** 2 + j ** 2 - 2.0 * u * i) / (2.0 * j)
    w = np.sqrt(arm ** 2 - u ** 2 - v ** 2)
    w = np.where(ez[:, 2] > 0.0, -w, w)
    return c1 + u[:, None] * ex + v[:, None] * ey + w[:, None] * ez


def symmetrized_errors(delta: KlipperDelta, rotation_deg: float, arm: float,
                       rings: int = 64, spokes: int = 180) -> tuple[float, float]:
    """(worst carriage-height difference, worst toolhead-position difference), mm,
    over a polar grid of the print area (radius ``build_radius``), between
    Klipper's towers and symmetric ones (chain 1 at ``rotation_deg``, radius
    delta_radius, arms ``arm``): the first for one toolhead position
    (|s_k - s'_k|, the inverse kinematics), the second for one set of stepper
    positions (|p - p'| with p' the symmetric towers' toolhead at Klipper's s_k)."""
    p = _print_area(delta.build_radius(), rings, spokes)
    chains = list(_chains(delta.angles))
    towers = delta.towers_mm()[chains]
    sym = np.radians(rotation_deg + 120.0 * np.arange(3))
    sym_towers = delta.delta_radius * np.stack([np.cos(sym), np.sin(sym)], axis=-1)
    arms = np.array(delta.arm_lengths)[chains]
    s = np.sqrt(arms ** 2 - np.sum((towers - p[:, None]) ** 2, axis=-1))
    centres = np.concatenate([np.broadcast_to(sym_towers, s.shape + (2,)), s[..., None]], -1)
    with np.errstate(invalid="ignore"):  # out of the symmetric towers' reach: NaN, below
        s_sym = np.sqrt(arm ** 2 - np.sum((sym_towers - p[:, None]) ** 2, axis=-1))
        moved = _lower_intersection(centres, arm)
    position = np.linalg.norm(moved - np.c_[p, np.zeros(len(p))], axis=-1)
    if not (np.all(np.isfinite(s_sym)) and np.all(np.isfinite(position))):
        return math.inf, math.inf
    return float(np.max(np.abs(s - s_sym))), float(np.max(position))


def _describe(delta: KlipperDelta) -> str:
    return ", ".join(f"{t.upper()} {a:g} deg, arm {L:g} mm"
                     for t, a, L in zip(TOWERS, delta.angles, delta.arm_lengths))


def tower_map(delta: KlipperDelta, symmetrize: bool = False) -> TowerMap:
    """The mapping of ``delta`` onto the linear Delta.  Exact for towers 120 degrees
    apart and equal arms (to 1e-6 deg, 1e-6 mm); otherwise KlipperConfigError
    naming the option, unless ``symmetrize`` (see the module docstring)."""
    chains = _chains(delta.angles)
    _check_counter_clockwise(delta, chains)
    mean, devs = _fit(delta, chains)
    arm = sum(delta.arm_lengths) / 3.0
    arm_devs = tuple(delta.arm_lengths[k] - arm for k in chains)
    worst_angle = max(range(3), key=lambda i: abs(devs[i]))
    worst_arm = max(range(3), key=lambda i: abs(arm_devs[i]))
    exact = abs(devs[worst_angle]) <= EXACT_ANGLE_DEG and abs(arm_devs[worst_arm]) <= EXACT_ARM_MM
    if exact:
        return TowerMap(delta.angles[0] % 360.0, chains, delta.delta_radius,
                        delta.arm_lengths[0], devs, arm_devs, 0.0, 0.0)
    height, position = symmetrized_errors(delta, mean, arm)
    tower_a, tower_r = TOWERS[chains[worst_angle]], TOWERS[chains[worst_arm]]
    if abs(devs[worst_angle]) > MAX_ANGLE_DEVIATION_DEG:
        raise KlipperConfigError(
            f"[stepper_{tower_a}] angle = {delta.angles[chains[worst_angle]]:g} deg: "
            f"{abs(devs[worst_angle]):.3g} deg off towers 120 deg apart ({_describe(delta)}), "
            f"more than {MAX_ANGLE_DEVIATION_DEG:g} deg; the linear Delta model has symmetric "
            "towers")
    if abs(arm_devs[worst_arm]) > MAX_ARM_SPREAD * arm:
        raise KlipperConfigError(
            f"[stepper_{tower_r}] arm_length = {delta.arm_lengths[chains[worst_arm]]:g} mm: "
            f"{abs(arm_devs[worst_arm]):.3g} mm off the mean arm {arm:.6g} mm, more than "
            f"{100 * MAX_ARM_SPREAD:g} %; the linear Delta model has equal arms")
    if not math.isfinite(position):
        raise KlipperConfigError(
            f"the towers are not symmetric ({_describe(delta)}) and symmetric towers with the "
            f"mean arm {arm:.6g} mm do not reach the whole print area (radius "
            f"{delta.build_radius():.6g} mm); the linear Delta model has symmetric towers")
    if not symmetrize:
        which = (f"[stepper_{tower_a}] angle = {delta.angles[chains[worst_angle]]:g} deg"
                 if abs(devs[worst_angle]) > EXACT_ANGLE_DEG else
                 f"[stepper_{tower_r}] arm_length = {delta.arm_lengths[chains[worst_arm]]:g} mm")
        raise KlipperConfigError(
            f"{which}: the towers are not symmetric ({_describe(delta)}) and the linear Delta "
            "model has towers 120 deg apart and equal arms; --symmetrize replaces them by the "
            f"nearest symmetric set (mean arm {arm:.6g} mm), which moves the toolhead by up "
            f"to {position:.3g} mm and the carriage heights by up to {height:.3g} mm over "
            "the print area")
    return TowerMap(mean, chains, delta.delta_radius, arm, devs, arm_devs, height, position)
