"""ctypes binding of the real-loop C controller of ``examples/controller``
(delta_loop.h: Codourey's laws with saturation, anti-windup, fault handling,
a filtered velocity estimate and a jerk-limited online reference).

``build_library`` compiles it with the lumped model's kernels
(generated/c/delta_model.c) and the strict C99 flags into a shared library;
``CLoop`` owns one caller-side ``dl_state`` and ticks it.  The closed-loop
drivers are in ``c_closed_loop``.
"""

from __future__ import annotations

import ctypes as ct
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..checking.check import STRICT_FLAGS, c_compiler
from .c_example import EXAMPLE_DIR, GENERATED_C
from .controllers import KINDS, CodoureyConfig
from .jerk_profile import JerkLimits

SOURCES = ("delta_loop.c", "delta_online.c", "delta_jerk.c")
#: Return codes and flags of delta_loop.h
OK, UNREACHABLE, SINGULAR, BAD_INPUT, STOPPED, BUSY = 0, 1, 2, 3, 8, 9
SAT_1, SAT_2, SAT_3, HELD, SAFE_STOP, STANDSTILL, WINDUP_HELD, MOVING = (
    1, 2, 4, 8, 16, 32, 64, 128)

_V3 = ct.c_double * 3


class _Params(ct.Structure):
    _fields_ = [(n, ct.c_double) for n in (
        "r_a", "r_b", "l_a", "l_b", "m_plate", "m_payload", "m_forearm", "m_arm", "m_elbow",
        "i_motor", "r_forearm", "g")]


class _Limits(ct.Structure):
    _fields_ = [("v_max", ct.c_double), ("a_max", ct.c_double), ("j_max", ct.c_double)]


class _Config(ct.Structure):
    _fields_ = [("p", _Params), ("dt", ct.c_double), ("law", ct.c_int), ("decouple", ct.c_int),
                ("gravity", ct.c_int), ("anti_windup", ct.c_int), ("kp", ct.c_double),
                ("kd", ct.c_double), ("ki", ct.c_double), ("inertia", _V3),
                ("phase_shift", ct.c_double), ("tau_max", _V3), ("velocity_cutoff", ct.c_double),
                ("fault_limit", ct.c_int), ("stop_damping", ct.c_double),
                ("standstill_speed", ct.c_double), ("limits", _Limits)]


class Reference(ct.Structure):
    """dl_reference: q, qd, qdd (rad, rad/s, rad/s^2), x, xdd (m, m/s^2)."""

    _fields_ = [(n, _V3) for n in ("q", "qd", "qdd", "x", "xdd")]


class _Profile(ct.Structure):
    _fields_ = [(n, ct.c_double) for n in ("length", "jerk", "t_j", "t_a", "t_v")]


class _Move(ct.Structure):
    _fields_ = [("x0", _V3), ("x1", _V3), ("dir", _V3), ("prof", _Profile)]


class _State(ct.Structure):
    _fields_ = [("cfg", _Config), ("m_nt", ct.c_double), ("mb_rgb", ct.c_double),
                ("i_b", ct.c_double), ("pole", ct.c_double), ("flags", ct.c_uint),
                ("status", ct.c_int), ("consecutive_faults", ct.c_int), ("faults", ct.c_long),
                ("ticks", ct.c_long), ("qd_hat", _V3), ("tau", _V3), ("tau_ff", _V3),
                ("tau_fb", _V3), ("integral", _V3), ("q_prev", _V3), ("qr_prev", _V3),
                ("qdr_hat", _V3), ("tau_good", _V3), ("g_good", _V3), ("have_prev", ct.c_int),
                ("gap", ct.c_long), ("move", _Move), ("move_ticks", ct.c_long),
                ("x_set", _V3), ("have_set", ct.c_int)]


def build_library(out: Path) -> ct.CDLL:
    """Compile delta_loop.c, delta_online.c, delta_jerk.c and generated/c/delta_model.c
    with the strict C99 flags into the shared library ``out`` and load it; a
    compiler error raises RuntimeError with its messages; a struct layout that
    differs from this binding's raises RuntimeError too."""
    cc = c_compiler()
    if cc is None:
        raise RuntimeError("no C compiler found (tried cc, gcc, clang)")
    sources = [*(EXAMPLE_DIR / s for s in SOURCES), GENERATED_C / "delta_model.c"]
    cmd = [cc, *STRICT_FLAGS, "-fPIC", "-shared", f"-I{GENERATED_C}", *map(str, sources),
           "-lm", "-o", str(out)]
    try:
        subprocess.run(cmd, check=True, capture_output=True, text=True)
    except subprocess.CalledProcessError as exc:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{exc.stderr}") from None
    lib = ct.CDLL(str(out))
    for name, struct in (("dl_config_size", _Config), ("dl_state_size", _State)):
        fn = getattr(lib, name)
        fn.restype = ct.c_ulong
        if fn() != ct.sizeof(struct):
            raise RuntimeError(f"{name}() = {fn()} bytes, the binding's struct has "
                               f"{ct.sizeof(struct)}: delta_loop.h and c_loop.py disagree")
    return lib


@dataclass(frozen=True)
class LoopSettings:
    """The C controller's settings beyond Codourey's law (delta_loop.h, SI units).

    tau_max: saturation per motor (N m).  ki: integral gain (1/s^3; 0 in
    Codourey's laws), anti_windup: conditional integration.  velocity_cutoff:
    f_c of the velocity estimate (Hz; 0: the backward difference, as the Python
    controllers).  fault_limit: consecutive faults before the safe stop;
    stop_damping (1/s) and standstill_speed (rad/s) of the safe stop.
    limits: the online move's path limits.
    """

    tau_max: float = np.inf
    ki: float = 0.0
    anti_windup: bool = True
    velocity_cutoff: float = 0.0
    fault_limit: int = 5
    stop_damping: float = 40.0
    standstill_speed: float = 0.01
    limits: JerkLimits = JerkLimits(1.0, 10.0, 200.0)

    def __post_init__(self) -> None:
        if int(self.fault_limit) != self.fault_limit or self.fault_limit < 1:
            raise ValueError(f"LoopSettings.fault_limit = {self.fault_limit!r}: must be an "
                             "integer >= 1")
        for name in ("ki", "velocity_cutoff", "stop_damping", "standstill_speed"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0.0):
                raise ValueError(f"LoopSettings.{name} = {v!r}: must be finite and >= 0")
        if not self.tau_max > 0.0:
            raise ValueError(f"LoopSettings.tau_max = {self.tau_max!r} N m: must be > 0")


def reference(q, qd, qdd, x, xdd) -> Reference:
    """A dl_reference from five 3-vectors."""
    return Reference(*(_V3(*map(float, v)) for v in (q, qd, qdd, x, xdd)))


class CLoop:
    """One C controller: law ``law`` (CodoureyConfig: kind, gains, decouple,
    gravity, phase_shift) on the model parameters ``p``, constant inertia I_c
    ``inertia`` (3,), period ``dt`` (s) and ``settings``."""

    def __init__(self, lib: ct.CDLL, p, law: CodoureyConfig, inertia, dt: float,
                 settings: LoopSettings = LoopSettings()):
        self.lib, self.state = lib, _State()
        lim = settings.limits
        self.config = _Config(
            _Params(*map(float, p)), float(dt), KINDS.index(law.kind), int(law.decouple),
            int(law.gravity), int(settings.anti_windup), law.gains.kp, law.gains.kd,
            float(settings.ki), _V3(*map(float, inertia)), float(law.phase_shift),
            _V3(*[float(settings.tau_max)] * 3), float(settings.velocity_cutoff),
            int(settings.fault_limit), float(settings.stop_damping),
            float(settings.standstill_speed), _Limits(lim.v_max, lim.a_max, lim.j_max))
        st = lib.dl_init(ct.byref(self.state), ct.byref(self.config))
        if st != OK:
            raise ValueError(f"dl_init refused the configuration (status {st}): {self.config}")
        self._tau = _V3()

    def tick(self, now: Reference, ahead: Reference | None, q_m) -> tuple[np.ndarray, int]:
        """dl_tick: (tau (3,) N m, return code)."""
        st = self.lib.dl_tick(ct.byref(self.state), ct.byref(now),
                              None if ahead is None else ct.byref(ahead),
                              _V3(*map(float, q_m)), self._tau)
        return np.array(self._tau[:]), st

    def tick_online(self, q_m) -> tuple[np.ndarray, int]:
        """dl_tick_online: (tau (3,) N m, return code)."""
        st = self.lib.dl_tick_online(ct.byref(self.state), _V3(*map(float, q_m)), self._tau)
        return np.array(self._tau[:]), st

    def set_position(self, x) -> int:
        return self.lib.dl_set_position(ct.byref(self.state), _V3(*map(float, x)))

    def move_to(self, x) -> int:
        return self.lib.dl_move_to(ct.byref(self.state), _V3(*map(float, x)))

    def reset(self) -> None:
        self.lib.dl_reset(ct.byref(self.state))

    @property
    def flags(self) -> int:
        return int(self.state.flags)

    @property
    def qd_hat(self) -> np.ndarray:
        return np.array(self.state.qd_hat[:])

    @property
    def integral(self) -> np.ndarray:
        return np.array(self.state.integral[:])


def c_profile(lib: ct.CDLL, length: float, limits: JerkLimits, t) -> np.ndarray:
    """dl_profile_plan then dl_profile_eval at times t (N,): (N, 4) s, s', s'', s'''
    (m, m/s, m/s^2, m/s^3); ValueError if the C planner refuses the input."""
    prof = _Profile()
    st = lib.dl_profile_plan(ct.c_double(length), ct.byref(_Limits(limits.v_max, limits.a_max,
                                                                  limits.j_max)), ct.byref(prof))
    if st != OK:
        raise ValueError(f"dl_profile_plan({length!r}, {limits}) returned {st}")
    out, row = [], (ct.c_double * 4)()
    for tk in np.asarray(t, dtype=float):
        lib.dl_profile_eval(ct.byref(prof), ct.c_double(tk), row)
        out.append(row[:])
    return np.array(out)
