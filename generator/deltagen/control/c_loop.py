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
from types import SimpleNamespace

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

def _structs(real) -> SimpleNamespace:
    """The ctypes mirrors of delta_loop.h's structs with reals of type ``real``
    (c_double, or c_float for the -DDL_FLOAT build)."""
    v3 = real * 3

    class Params(ct.Structure):
        _fields_ = [(n, real) for n in (
            "r_a", "r_b", "l_a", "l_b", "m_plate", "m_payload", "m_forearm", "m_arm", "m_elbow",
            "i_motor", "r_forearm", "g")]

    class Limits(ct.Structure):
        _fields_ = [("v_max", real), ("a_max", real), ("j_max", real)]

    class Config(ct.Structure):
        _fields_ = [("p", Params), ("dt", real), ("law", ct.c_int), ("decouple", ct.c_int),
                    ("gravity", ct.c_int), ("anti_windup", ct.c_int), ("kp", real), ("kd", real),
                    ("ki", real), ("inertia", v3), ("phase_shift", real), ("tau_max", v3),
                    ("velocity_cutoff", real), ("fault_limit", ct.c_int), ("stop_damping", real),
                    ("standstill_speed", real), ("limits", Limits)]

    class Reference(ct.Structure):
        """dl_reference: q, qd, qdd (rad, rad/s, rad/s^2), x, xdd (m, m/s^2)."""
        _fields_ = [(n, v3) for n in ("q", "qd", "qdd", "x", "xdd")]

    class Profile(ct.Structure):
        _fields_ = [(n, real) for n in ("length", "jerk", "t_j", "t_a", "t_v")]

    class Move(ct.Structure):
        _fields_ = [("x0", v3), ("x1", v3), ("dir", v3), ("prof", Profile)]

    class State(ct.Structure):
        _fields_ = [("cfg", Config), ("m_nt", real), ("mb_rgb", real), ("i_b", real),
                    ("pole", real), ("flags", ct.c_uint), ("status", ct.c_int),
                    ("consecutive_faults", ct.c_int), ("faults", ct.c_long), ("ticks", ct.c_long),
                    ("qd_hat", v3), ("tau", v3), ("tau_ff", v3), ("tau_fb", v3),
                    ("integral", v3), ("q_prev", v3), ("qr_prev", v3), ("qdr_hat", v3),
                    ("tau_good", v3), ("g_good", v3), ("have_prev", ct.c_int), ("gap", ct.c_long),
                    ("move", Move), ("move_ticks", ct.c_long), ("x_set", v3),
                    ("have_set", ct.c_int), ("configured", ct.c_int)]

    return SimpleNamespace(real=real, V3=v3, Params=Params, Limits=Limits, Config=Config,
                           Reference=Reference, Profile=Profile, Move=Move, State=State)


#: The struct mirrors of the double (default) and float (-DDL_FLOAT) builds
TYPES = {"double": _structs(ct.c_double), "float": _structs(ct.c_float)}
#: The kernels file and the extra flags of each build
_BUILDS = {"double": ("delta_model.c", ()),
           "float": ("deltaf_model.c", ("-DDL_FLOAT", "-Wdouble-promotion"))}


def build_library(out: Path, precision: str = "double") -> ct.CDLL:
    """Compile delta_loop.c, delta_online.c, delta_jerk.c and the lumped model's
    kernels (generated/c/delta_model.c; deltaf_model.c and -DDL_FLOAT for
    ``precision`` "float") with the strict C99 flags into the shared library
    ``out`` and load it; its ``dl_types`` are the matching struct mirrors.  A
    compiler error raises RuntimeError with its messages, and so does a struct
    layout that differs from the binding's."""
    if precision not in _BUILDS:
        raise ValueError(f"precision = {precision!r}: must be one of {', '.join(_BUILDS)}")
    cc = c_compiler()
    if cc is None:
        raise RuntimeError("no C compiler found (tried cc, gcc, clang)")
    kernels, extra = _BUILDS[precision]
    sources = [*(EXAMPLE_DIR / s for s in SOURCES), GENERATED_C / kernels]
    cmd = [cc, *STRICT_FLAGS, *extra, "-fPIC", "-shared", f"-I{GENERATED_C}",
           *map(str, sources), "-lm", "-o", str(out)]
    try:
        subprocess.run(cmd, check=True, capture_output=True, text=True)
    except subprocess.CalledProcessError as exc:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{exc.stderr}") from None
    lib = ct.CDLL(str(out))
    types = TYPES[precision]
    for name, struct in (("dl_config_size", types.Config), ("dl_state_size", types.State)):
        fn = getattr(lib, name)
        fn.restype = ct.c_ulong
        if fn() != ct.sizeof(struct):
            raise RuntimeError(f"{name}() = {fn()} bytes, the binding's struct has "
                               f"{ct.sizeof(struct)}: delta_loop.h and c_loop.py disagree")
    lib.dl_types = types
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


class CLoop:
    """One C controller: law ``law`` (CodoureyConfig: kind, gains, decouple,
    gravity, phase_shift) on the model parameters ``p``, constant inertia I_c
    ``inertia`` (3,), period ``dt`` (s) and ``settings``, in the precision of
    the library ``lib`` (``build_library``)."""

    def __init__(self, lib: ct.CDLL, p, law: CodoureyConfig, inertia, dt: float,
                 settings: LoopSettings = LoopSettings()):
        self.lib, self.types = lib, lib.dl_types
        t = self.types
        self.state, lim = t.State(), settings.limits
        self.config = t.Config(
            t.Params(*map(float, p)), float(dt), KINDS.index(law.kind), int(law.decouple),
            int(law.gravity), int(settings.anti_windup), law.gains.kp, law.gains.kd,
            float(settings.ki), self._v3(inertia), float(law.phase_shift),
            self._v3([settings.tau_max] * 3), float(settings.velocity_cutoff),
            int(settings.fault_limit), float(settings.stop_damping),
            float(settings.standstill_speed), t.Limits(lim.v_max, lim.a_max, lim.j_max))
        st = lib.dl_init(ct.byref(self.state), ct.byref(self.config))
        if st != OK:
            raise ValueError(f"dl_init refused the configuration (status {st}): {self.config}")
        self._tau = t.V3()

    def _v3(self, v):
        return self.types.V3(*map(float, v))

    def reference(self, q, qd, qdd, x, xdd):
        """A dl_reference from five 3-vectors (rad, rad/s, rad/s^2, m, m/s^2)."""
        return self.types.Reference(*map(self._v3, (q, qd, qdd, x, xdd)))

    def tick(self, now, ahead, q_m) -> tuple[np.ndarray, int]:
        """dl_tick with dl_references ``now``, ``ahead`` (or None): (tau (3,) N m, code)."""
        st = self.lib.dl_tick(ct.byref(self.state), ct.byref(now),
                              None if ahead is None else ct.byref(ahead), self._v3(q_m),
                              self._tau)
        return np.array(self._tau[:], dtype=float), st

    def tick_online(self, q_m) -> tuple[np.ndarray, int]:
        """dl_tick_online: (tau (3,) N m, return code)."""
        st = self.lib.dl_tick_online(ct.byref(self.state), self._v3(q_m), self._tau)
        return np.array(self._tau[:], dtype=float), st

    def set_position(self, x) -> int:
        return self.lib.dl_set_position(ct.byref(self.state), self._v3(x))

    def move_to(self, x) -> int:
        return self.lib.dl_move_to(ct.byref(self.state), self._v3(x))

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
    """dl_profile_plan then dl_profile_eval at times t (N,): (N, 4) s and its first
    three derivatives (m, m/s, m/s^2, m/s^3); ValueError if the C planner refuses
    the input."""
    types = lib.dl_types
    real, prof = types.real, types.Profile()
    lim = types.Limits(limits.v_max, limits.a_max, limits.j_max)
    st = lib.dl_profile_plan(real(length), ct.byref(lim), ct.byref(prof))
    if st != OK:
        raise ValueError(f"dl_profile_plan({length!r}, {limits}) returned {st}")
    out, row = [], (real * 4)()
    for tk in np.asarray(t, dtype=float):
        lib.dl_profile_eval(ct.byref(prof), real(tk), row)
        out.append(row[:])
    return np.array(out)
