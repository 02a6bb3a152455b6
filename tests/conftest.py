"""Shared fixtures of the numeric suite: ONE canonical set of robots, ONE seeded
state sampler, the generated NumPy module (``model``) and the generated C
library (``cmodel``).

Every numeric test takes its robots from ``ROBOTS`` (through the ``robot``
fixture) and its states from ``sample_states``; nothing else draws random
numbers without a seed.
"""

from __future__ import annotations

import ctypes
import functools
import importlib.util
import os
import shutil
import subprocess
import types
import warnings
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pytest

import reference as ref

ROOT = Path(__file__).resolve().parents[1]
NUMPY_MODEL = ROOT / "generated" / "python" / "delta_model.py"
ROD_NUMPY_MODEL = ROOT / "generated" / "python" / "delta_rod_model.py"
C_DIR = ROOT / "generated" / "c"
C_HEADER = C_DIR / "delta_model.h"

TWO_THIRDS = 2.0 / 3.0


# ------------------------------------------------------------------ robots
def _sqrt3(k):
    return float(np.sqrt(3.0)) * k


#: Presets of docs/model.md, parameters in the conventions order
#: (r_a, r_b, l_a, l_b, m_plate, m_payload, m_forearm, m_arm, m_elbow, i_motor,
#: r_forearm, g).
PRESET_ROBOTS = [
    # Autonox RL5, CAD-derived public model (testbedCIIRC/delta-robot-public):
    # every number is published (in that repository); payload 0.  The uniform-arm
    # parameterisation is an approximation (real arm CoM at 0.2463 m, not l_a/2).
    ("autonox_rl5", (0.330, 0.125, 0.420, 1.055,
                     3.594, 0.0, 1.05, 3.696, 0.226, 0.626175, TWO_THIRDS, 9.81)),
    # IRB 360-like, Williams' geometry (Pieces98/Deltarobot_Kinematics):
    # r_a = sqrt(3)/6 * 0.567, r_b = sqrt(3)/3 * 0.076, l_a = 0.524, l_b = 1.244.
    # ASSUMED masses and inertia (none are published): plate 1.0, payload 0.5,
    # forearm 0.5, arm 1.5, elbow 0.15 kg, i_motor 0.3 kg m^2.
    ("irb360_like", (_sqrt3(0.567) / 6.0, _sqrt3(0.076) / 3.0, 0.524, 1.244,
                     1.0, 0.5, 0.5, 1.5, 0.15, 0.3, TWO_THIRDS, 9.81)),
    # Small Delta of the public kinematics tutorial: f = 457.3, e = 115, rf = 112,
    # re = 232 mm; radii are inradii side/(2 sqrt 3).
    # ASSUMED masses (geometry only is published): plate 0.05, payload 0.01,
    # forearm 0.02, arm 0.03, elbow 0.005 kg, i_motor 1e-4 kg m^2.
    ("hobby_tutorial", (0.4573 / (2.0 * float(np.sqrt(3.0))), 0.115 / (2.0 * float(np.sqrt(3.0))),
                        0.112, 0.232, 0.05, 0.01, 0.02, 0.03, 0.005, 1e-4, TWO_THIRDS, 9.81)),
    # Clavel's Delta, second-hand (public course project citing Clavel 1991, p. 63):
    # arm 0.1, elbow 0.018, forearm 0.045, plate 0.1 kg, l_a = 0.2 m.
    # ASSUMED: l_b = 2 l_a and r_a - r_b = 0.63 l_a (the project's assumptions),
    # the split r_b = 0.05 m (ours), payload 0 and i_motor 5e-4 kg m^2 (ours).
    ("clavel", (0.05 + 0.63 * 0.2, 0.05, 0.2, 2.0 * 0.2,
                0.1, 0.0, 0.045, 0.1, 0.018, 5e-4, TWO_THIRDS, 9.81)),
]


def _random_robots(n=6, seed=20240611):
    """Seeded random robots: r_a in [0.1, 0.4] m, r_b in [0.02, 0.6 r_a],
    l_a in [0.15, 0.6] m, l_b in [1.8, 3] l_a, masses of plausible size, any
    r_forearm in [0, 1], g = 9.81."""
    rng = np.random.default_rng(seed)
    robots = []
    for k in range(n):
        r_a = rng.uniform(0.1, 0.4)
        r_b = rng.uniform(0.02, 0.6 * r_a)
        l_a = rng.uniform(0.15, 0.6)
        l_b = rng.uniform(1.8, 3.0) * l_a
        scale = l_a / 0.4  # masses grow with the size of the robot
        m_plate = scale * rng.uniform(0.2, 3.0)
        m_payload = scale * rng.uniform(0.0, 1.0)
        m_forearm = scale * rng.uniform(0.05, 1.0)
        m_arm = scale * rng.uniform(0.1, 3.0)
        m_elbow = scale * rng.uniform(0.01, 0.3)
        i_motor = scale ** 2 * rng.uniform(1e-3, 0.6)
        r_forearm = rng.uniform(0.0, 1.0)
        robots.append((f"random{k}", tuple(float(v) for v in (
            r_a, r_b, l_a, l_b, m_plate, m_payload, m_forearm, m_arm, m_elbow,
            i_motor, r_forearm, 9.81))))
    return robots


ROBOTS = PRESET_ROBOTS + _random_robots()
ROBOT_IDS = [name for name, _ in ROBOTS]
ROBOT_BY_NAME = dict(ROBOTS)


@pytest.fixture(params=ROBOTS, ids=ROBOT_IDS)
def robot(request):
    """(name, p): every canonical robot in turn."""
    return request.param


# ------------------------------------------------------------------ sampler
#: Range of the sampled joint angles (rad): from 40 deg up to 80 deg down.
Q_RANGE = (-0.7, 1.4)
#: Singularity margin of the sampled states, for both measures of the
#: contract (|det S|/l_b^3 and min |s_i.b_i|/(l_a l_b)), computed by the reference.
SING_MARGIN = 1e-3


@functools.lru_cache(maxsize=None)
def _sample(model, p, n, seed):
    rng = np.random.default_rng(seed)
    fk = ref.fk_newton if model is None else model.fk
    q_all, x_all = [], []
    have = 0
    for _ in range(50):
        q = rng.uniform(*Q_RANGE, size=(max(4 * n, 64), 3))
        x = np.asarray(fk(p, q), dtype=float)
        with np.errstate(invalid="ignore"):
            sb = np.sum(ref.s_vectors(p, q, x) * ref.b_vectors(p, q), axis=-1)
            v = ref.unpack(p)
            # s_i.b_i < 0 on every arm is exactly the conventions' elbows-out
            # test (P_u E_w - P_w E_u = -s_i.b_i / ...), so ik(fk(q)) = q holds.
            elbows_out = np.all(sb / (v["l_a"] * v["l_b"]) < -SING_MARGIN, axis=-1)
            keep = (np.all(np.isfinite(x), axis=-1) & elbows_out
                    & (ref.sing_type2(p, q, x) > SING_MARGIN)
                    & (ref.sing_type1(p, q, x) > SING_MARGIN))
        q_all.append(q[keep])
        x_all.append(x[keep])
        have += int(keep.sum())
        if have >= n:
            break
    if have < n:
        raise RuntimeError(f"sampler found only {have} of {n} states for p = {p}")
    q = np.concatenate(q_all)[:n]
    x = np.concatenate(x_all)[:n]
    qd = rng.uniform(-3.0, 3.0, size=(n, 3))       # a few rad/s
    qdd = rng.uniform(-30.0, 30.0, size=(n, 3))    # tens of rad/s^2
    for a in (q, x, qd, qdd):
        a.setflags(write=False)
    return q, x, qd, qdd


def sample_states(model, p, n, seed):
    """(q, x, qd, qdd), each (n, 3), for robot p.

    q uniform in Q_RANGE, kept where ``fk`` (the generated ``model.fk``, or the
    reference Newton FK when model is None) is finite, elbows out, and both
    singularity measures (reference) exceed SING_MARGIN; x is that fk.
    qd uniform in [-3, 3] rad/s, qdd uniform in [-30, 30] rad/s^2.
    Deterministic for (model, p, n, seed); the arrays are read-only.
    """
    return _sample(model, tuple(float(v) for v in p), int(n), int(seed))


#: Relative distances from the singular boundary of the states ``boundary_states`` makes.
BOUNDARY_STEPS = np.logspace(-1.0, -10.0, 19)


def boundary_states(model, p, n_lines, seed, limit):
    """q (m, 3) ever closer to a singular boundary of robot p, m <= n_lines * 19.

    From the states of ``sample_states`` along seeded random unit directions:
    limit "assembly" walks in q until ``model.fk`` fails (the spheres stop
    meeting: type 2, mu2 -> 0); limit "reach" walks the plate in x until
    ``model.ik`` fails (an arm stretched or folded: type 1, mu1 -> 0), q = ik(x).
    The boundary t* is bisected to double precision; the states sit at
    t* (1 - BOUNDARY_STEPS) (lines that meet no boundary within 8 rad or
    8 (l_a + l_b) are dropped).
    """
    q0, x0, _, _ = sample_states(model, p, n_lines, seed)
    return _walk_to_boundary(model, p, q0, x0, seed, p[2] + p[3], limit)


def _walk_to_boundary(model, p, q0, x0, seed, length, limit):
    """The states of ``boundary_states`` from the start states (q0, x0): steps of 1
    (rad or m) in q for "assembly", of ``length`` (m) in x for "reach"."""
    n_lines = len(q0)
    rng = np.random.default_rng(seed + 7919)
    d = rng.normal(size=(n_lines, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    base, step = (q0, 1.0) if limit == "assembly" else (x0, length)

    def valid(t):
        pts = base + (t * step)[:, None] * d
        out = model.fk(p, pts) if limit == "assembly" else model.ik(p, pts)
        return np.all(np.isfinite(out), axis=1)

    lo, hi = np.zeros(n_lines), np.full(n_lines, 0.05)
    for _ in range(8):
        grow = valid(hi) & (hi < 8.0)
        lo, hi = np.where(grow, hi, lo), np.where(grow, 2 * hi, hi)
    keep = ~valid(hi)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        ok = valid(mid)
        lo, hi = np.where(ok, mid, lo), np.where(ok, hi, mid)
    t = (lo[keep, None] * (1.0 - BOUNDARY_STEPS[None])).reshape(-1)
    pts = np.repeat(base[keep], len(BOUNDARY_STEPS), 0) + (t * step)[:, None] * np.repeat(
        d[keep], len(BOUNDARY_STEPS), 0)
    q = pts if limit == "assembly" else model.ik(p, pts)
    return q[np.all(np.isfinite(q), axis=1)]


# ------------------------------------------------------------------ linear Delta
LINEAR_NUMPY_MODEL = ROOT / "generated" / "python" / "delta_linear_model.py"

#: Linear Deltas (three vertical rails), parameters in the order of
#: linear_reference.LINEAR_PARAM_NAMES (r_a, r_b, l_b, m_plate, m_payload,
#: m_forearm, m_carriage, r_forearm, g).  No published machine: every number
#: is ASSUMED, of the size of the machines named.
LINEAR_PRESET_ROBOTS = [
    # printer-sized: rails at 0.135 m, plate joints at 0.03 m, forearms 0.215 m
    ("printer_small", (0.135, 0.03, 0.215, 0.06, 0.02, 0.02, 0.12, TWO_THIRDS, 9.81)),
    # the robot `deltagen check` uses for the linear model (linear_params.CHECK_LINEAR_ROBOT)
    ("check_robot", (0.2, 0.04, 0.3, 0.3, 0.1, 0.05, 0.4, TWO_THIRDS, 9.81)),
    # pick-and-place size, heavy carriages, half the forearm lumped at each end
    ("large_rails", (0.45, 0.08, 0.9, 1.2, 0.5, 0.4, 2.5, 0.5, 9.81)),
]


def _random_linear_robots(n=4, seed=20261216):
    """Seeded random linear Deltas: r_a in [0.1, 0.5] m, r_b in [0.02, 0.5 r_a],
    l_b in [1.3, 3] (r_a - r_b), masses growing with l_b, r_forearm in [0, 1]."""
    rng = np.random.default_rng(seed)
    robots = []
    for k in range(n):
        r_a = rng.uniform(0.1, 0.5)
        r_b = rng.uniform(0.02, 0.5 * r_a)
        l_b = rng.uniform(1.3, 3.0) * (r_a - r_b)
        scale = l_b / 0.3
        robots.append((f"linear_random{k}", tuple(float(v) for v in (
            r_a, r_b, l_b, scale * rng.uniform(0.05, 1.5), scale * rng.uniform(0.0, 0.5),
            scale * rng.uniform(0.01, 0.3), scale * rng.uniform(0.05, 2.0),
            rng.uniform(0.0, 1.0), 9.81))))
    return robots


LINEAR_ROBOTS = LINEAR_PRESET_ROBOTS + _random_linear_robots()
LINEAR_ROBOT_IDS = [name for name, _ in LINEAR_ROBOTS]


@pytest.fixture(params=LINEAR_ROBOTS, ids=LINEAR_ROBOT_IDS)
def linear_robot(request):
    """(name, p): every canonical linear Delta in turn."""
    return request.param


@functools.lru_cache(maxsize=None)
def _sample_linear(p, n, seed):
    import linear_reference as lref

    rng = np.random.default_rng(seed)
    l_b, reach = p[2], p[2] - abs(p[0] - p[1])
    q_all, x_all, have = [], [], 0
    for _ in range(50):
        m = max(4 * n, 64)
        radius, angle = reach * np.sqrt(rng.uniform(size=m)), rng.uniform(0.0, 2 * np.pi, m)
        x = np.stack([radius * np.cos(angle), radius * np.sin(angle),
                      rng.uniform(-l_b, l_b, m)], axis=-1)
        q = lref.ik(p, x)
        with np.errstate(invalid="ignore"):
            keep = (np.all(np.isfinite(q), axis=-1) & (lref.sing_type1(p, q, x) > SING_MARGIN)
                    & (lref.sing_type2(p, q, x) > SING_MARGIN))
        q_all.append(q[keep])
        x_all.append(x[keep])
        have += int(keep.sum())
        if have >= n:
            break
    if have < n:
        raise RuntimeError(f"linear sampler found only {have} of {n} states for p = {p}")
    q, x = np.concatenate(q_all)[:n], np.concatenate(x_all)[:n]
    qd = rng.uniform(-0.5, 0.5, size=(n, 3))       # m/s
    qdd = rng.uniform(-10.0, 10.0, size=(n, 3))    # m/s^2
    for a in (q, x, qd, qdd):
        a.setflags(write=False)
    return q, x, qd, qdd


def sample_linear_states(p, n, seed):
    """(q, x, qd, qdd), each (n, 3), for the linear Delta p.

    x uniform in the cylinder of radius l_b - |r_a - r_b| about the axis and
    heights in [-l_b, l_b]; q = the reference ik(x), kept where it exists and
    both singularity measures of the reference (min |s_i.e_z| / l_b and
    |det S| / l_b^3) exceed SING_MARGIN.  qd uniform in [-0.5, 0.5] m/s, qdd in
    [-10, 10] m/s^2.  Deterministic for (p, n, seed); the arrays are read-only.
    """
    return _sample_linear(tuple(float(v) for v in p), int(n), int(seed))


def linear_boundary_states(model, p, n_lines, seed, limit):
    """q (m, 3) of the linear Delta ever closer to a singular boundary, as
    ``boundary_states``: "assembly" walks q until ``model.fk`` fails (type 2),
    "reach" walks x until ``model.ik`` fails (a forearm perpendicular to its
    rail: type 1), q = ik(x)."""
    q0, x0, _, _ = sample_linear_states(p, n_lines, seed)
    return _walk_to_boundary(model, p, q0, x0, seed, p[2], limit)


@pytest.fixture(scope="session")
def linear_model():
    """generated/python/delta_linear_model.py."""
    return load_numpy_model(LINEAR_NUMPY_MODEL, "delta_linear_model")


class LinearParams(ctypes.Structure):
    """struct delta_linear_params of generated/c/delta_linear_model.h (field order is the ABI)."""
    _fields_ = [(name, ctypes.c_double) for name in ("r_a", "r_b", "l_b", "m_plate",
                                                     "m_payload", "m_forearm", "m_carriage",
                                                     "r_forearm", "g")]


# ------------------------------------------------------------------ numpy model
def load_numpy_model(path=NUMPY_MODEL, name="delta_model"):
    if not Path(path).is_file():
        pytest.fail(f"{path} does not exist: run the generator first (make generate)")
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def load_rod_model():
    """generated/python/delta_rod_model.py (the forearms-as-rods model)."""
    return load_numpy_model(ROD_NUMPY_MODEL, "delta_rod_model")


@pytest.fixture(scope="session")
def model():
    """generated/python/delta_model.py, loaded from its path (no sys.path edits)."""
    return load_numpy_model()


@pytest.fixture(scope="session")
def rod_model():
    """generated/python/delta_rod_model.py."""
    return load_rod_model()


class ModelUnderTest(NamedTuple):
    """One emitted model: its kind, its C prefix and its NumPy module."""

    kind: str    # "lumped" or "rod"
    prefix: str  # "delta" or "delta_rod"
    module: types.ModuleType


@pytest.fixture(scope="session", params=["lumped", "rod"])
def both_models(request, model, rod_model):
    """Each emitted model in turn, for the tests that hold for both."""
    if request.param == "lumped":
        return ModelUnderTest("lumped", "delta", model)
    return ModelUnderTest("rod", "delta_rod", rod_model)


# ------------------------------------------------------------------ C model
class DeltaParams(ctypes.Structure):
    """struct delta_params of generated/c/delta_model.h (field order is the ABI)."""
    _fields_ = [(name, ctypes.c_double) for name in ref.PARAM_NAMES]


def c_compiler():
    for cc in ("cc", "gcc"):
        path = shutil.which(cc)
        if path:
            return path
    pytest.fail("no C compiler (cc or gcc) on PATH")


#: -O1 after C_FLAGS' -O2, as the sanitizers' own documentation advises (and the fuzz
#: builds use): the instrumented library compiles about a third faster.
SANITIZE_FLAGS = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-g", "-O1"]


def pytest_addoption(parser):
    parser.addoption("--c-sanitize", action="store_true", default=False,
                     help="build the generated C with ASan and UBSan (needs the runtimes "
                          "preloaded: see `make test`)")


C_FLAGS = ["-std=c99", "-pedantic", "-Wall", "-Wextra", "-Wconversion", "-Werror",
           "-O2", "-fPIC"]


def compile_c(args, what):
    """Run the compiler; on failure show its stderr."""
    try:
        return subprocess.run(args, check=True, capture_output=True, text=True)
    except subprocess.CalledProcessError as exc:
        pytest.fail(f"compiling {what} failed ({' '.join(exc.cmd)}):\n{exc.stderr}")


def compile_and_link(cc, flags, sources, out, libs=("-lm",)):
    """Each source compiled with ``flags`` to an object next to ``out``, one compiler
    per core at a time, then linked into ``out`` with the same flags: the wall time of
    a build of the large generated files is then that of the largest one."""
    from concurrent.futures import ThreadPoolExecutor

    compile_only = [f for f in flags if f != "-shared"]
    objects = [out.with_name(f"{out.name}-{Path(src).stem}.o") for src in sources]
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        list(pool.map(lambda so: compile_c([cc, *compile_only, "-c", str(so[0]),
                                            "-o", str(so[1])], Path(so[0]).name),
                      zip(sources, objects)))
    compile_c([cc, *flags, *map(str, objects), *libs, "-o", str(out)], f"linking {out.name}")
    return out


def _wrap(lib, prefix, name):
    n_in, out_shape = ref.KERNELS[name]
    fn = getattr(lib, prefix + name)
    dbl3 = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [ctypes.POINTER(DeltaParams)] + [dbl3] * (n_in + 1)
    fn.restype = ctypes.c_int
    n_out = int(np.prod(out_shape))

    def call(p, *states):
        if len(states) != n_in:
            raise TypeError(f"{prefix}{name} takes p and {n_in} state vectors")
        params = DeltaParams(*[float(v) for v in p])
        ins = [np.ascontiguousarray(s, dtype=np.float64).reshape(3) for s in states]
        out = np.full(n_out, 12345.0)  # sentinel: every element must be written
        status = fn(ctypes.byref(params),
                    *[a.ctypes.data_as(dbl3) for a in ins], out.ctypes.data_as(dbl3))
        return out.reshape(out_shape), int(status)

    call.__name__ = name
    return call


def shared_build_dir(tmp_path_factory, config) -> Path:
    """A folder every worker of this run sees: with pytest-xdist the run's base
    temporary folder (the parent of each worker's), else this process's own."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if hasattr(config, "workerinput") else base


@pytest.fixture(scope="session")
def c_library(tmp_path_factory, request):
    """Compile every generated/c/*.c with the contract's flags into a shared library.

    With ``--c-sanitize`` the library is built with AddressSanitizer and
    UndefinedBehaviorSanitizer (``make test`` runs the C tests once that way,
    with the sanitizer runtimes preloaded into Python).  The workers of one
    pytest-xdist run build it once between them: the first takes a lock on the
    shared folder and compiles; the others wait, then load the same file.
    """
    import fcntl
    import hashlib

    sources = sorted(C_DIR.glob("*.c"))
    if not C_HEADER.is_file() or not sources:
        pytest.fail(f"{C_HEADER} or the .c files next to it do not exist: run the generator")
    sanitize = SANITIZE_FLAGS if request.config.getoption("--c-sanitize") else []
    flags = [*C_FLAGS, *sanitize]
    key = hashlib.sha256("\0".join(flags).encode()
                         + b"".join(s.read_bytes() for s in sorted(C_DIR.glob("*.[ch]"))))
    shared = shared_build_dir(tmp_path_factory, request.config)
    out = shared / f"libdelta-{key.hexdigest()[:16]}.so"
    with open(out.with_suffix(".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not out.is_file():
            partial = out.with_suffix(".partial")
            compile_and_link(c_compiler(), [*flags, "-shared"], sources, partial)
            partial.rename(out)
    return ctypes.CDLL(str(out))


@pytest.fixture(scope="session")
def cmodel(c_library):
    """Python callables mirroring the NumPy kernels for ONE state:
    cmodel.NAME(p, *states) -> (out ndarray, status int)."""
    ns = types.SimpleNamespace(lib=c_library, OK=0, UNREACHABLE=1, SINGULAR=2, BAD_INPUT=3)
    for name in ref.KERNELS:
        setattr(ns, name, _wrap(c_library, "delta_", name))
    return ns


@pytest.fixture
def warnings_are_errors():
    """Any warning (numpy's error state at "warn" for every kind, underflow included)
    fails the test: the modules of the no-warning contract use it for every test."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(all="warn"):
            yield


def pytest_report_header(config):
    return [f"delta numpy model: {NUMPY_MODEL} (exists: {NUMPY_MODEL.is_file()})",
            f"delta C header: {C_HEADER} (exists: {C_HEADER.is_file()}); "
            f"compiler: {shutil.which('cc') or shutil.which('gcc')}",
            f"robots: {', '.join(ROBOT_IDS)}"]



# ------------------------------------------------------------------ one-state view
def _numpy_single(module):
    ns = types.SimpleNamespace(backend="numpy", OK=0, UNREACHABLE=1, SINGULAR=2, BAD_INPUT=3)
    for name in ref.KERNELS:
        fn = getattr(module, name + "_with_status")

        def call(p, *states, _fn=fn):
            out, status = _fn(p, *[np.asarray(s, dtype=float) for s in states])
            return np.asarray(out, dtype=float), int(np.asarray(status))

        setattr(ns, name, call)
    return ns


@pytest.fixture(params=["numpy", "c"])
def impl(request):
    """Both back ends behind one interface for a single state:
    impl.NAME(p, *states) -> (out ndarray, status int)."""
    if request.param == "numpy":
        return _numpy_single(request.getfixturevalue("model"))
    ns = request.getfixturevalue("cmodel")
    ns.backend = "c"
    return ns


# ------------------------------------------------------------------ special states
#: The contract's example of a type-2 singularity: at q = 0 the elbows are at
#: radius r_a + l_a = 0.4 and the plate joints at r_b = 0.05, so with x = 0 every
#: forearm is horizontal with length 0.35 = l_b (det S = 0).  The forearms are
#: then also perpendicular to b_i (vertical at q = 0): a type-1 singularity too.
#: Masses of plausible size (arbitrary).
TYPE2_ROBOT = (0.2, 0.05, 0.2, 0.35, 0.3, 0.0, 0.1, 0.2, 0.02, 1e-3, TWO_THIRDS, 9.81)
TYPE2_STATE = (np.zeros(3), np.zeros(3))

#: A type-2 singularity that is *not* type-1: q_i = 0.5 on every arm, plate in
#: the plane of the elbows (forearms horizontal, l_b chosen so that they close),
#: so s_i ⟂ z but s_i·b_i = -l_a sin(0.5)·l_b ≠ 0.
PURE_TYPE2_ROBOT = (0.2, 0.05, 0.2, 0.15 + 0.2 * float(np.cos(0.5)),
                    0.3, 0.0, 0.1, 0.2, 0.02, 1e-3, TWO_THIRDS, 9.81)
PURE_TYPE2_STATE = (np.full(3, 0.5), np.array([0.0, 0.0, -0.2 * float(np.sin(0.5))]))


def type1_singular_state(p, q1_candidates=np.linspace(1.5, 2.5, 21)):
    """(q, x) with the forearm of arm 1 aligned with arm 1 (s_1 ∥ C_1 - A_1, so
    s_1·b_1 = 0), arms 2 and 3 solved by the reference closed-form ik (elbows
    out); the first q1 of the candidates for which that works with a type-2
    measure > 1e-2.  Arm 1 stretched is as far from motor 1 as the plate can
    go, so the other arms reach it only when it points down and inwards
    (q1 > pi/2)."""
    v = ref.unpack(p)
    for q1 in q1_candidates:
        reach = v["l_a"] + v["l_b"]
        b1 = np.array([v["r_a"] + reach * np.cos(q1), 0.0, -reach * np.sin(q1)])
        x = b1 - np.array([v["r_b"], 0.0, 0.0])
        q = ref.ik_closed_form(p, x)
        q[0] = q1
        if np.all(np.isfinite(q)) and ref.sing_type2(p, q, x) > 1e-2:
            return q, x
    raise RuntimeError("no type-1 singular state found")


def no_assembly_q():
    """(p, q) of the RL5 with arm 2 folded inwards (q_2 = pi): the triangle of
    sphere centres has a circumradius 1.47 l_b, so the three spheres do not meet."""
    return ROBOT_BY_NAME["autonox_rl5"], np.array([0.0, np.pi, 0.0])


def circumradius_of_centres(p, q):
    """Circumradius of the triangle of sphere centres P_i = C_i - Rz(phi_i)[r_b,0,0]."""
    v = ref.unpack(p)
    off = np.stack([v["r_b"] * np.cos(ref.PHI), v["r_b"] * np.sin(ref.PHI), np.zeros(3)], -1)
    c = ref.elbows(p, q) - off
    a, b, d = (np.linalg.norm(c[i] - c[j]) for i, j in ((1, 2), (0, 2), (0, 1)))
    area = 0.5 * np.linalg.norm(np.cross(c[1] - c[0], c[2] - c[0]))
    return a * b * d / (4.0 * area)


def outputs_side_by_side(out, status):
    """A kernel's result as one array (*status.shape, size): the tuple of a fused
    kernel's outputs (control_terms) laid side by side, any other output flattened."""
    lead = np.shape(status)
    parts = out if isinstance(out, tuple) else (out,)
    return np.concatenate([np.reshape(a, lead + (-1,)) for a in parts], axis=-1)


# ------------------------------------------------------------------ four-axis Delta
#: The seven fourth-axis parameters, after the rotary twelve (delta4_params).
SHAFT_PARAM_NAMES = ("i_motor4", "i_tool", "m_shaft_upper", "l_shaft_upper",
                     "m_shaft_lower", "l_shaft_lower", "h_shaft")


def _four_axis_robots(seed=20261216):
    """Every canonical robot with a seeded fourth axis: h_shaft in [-0.1, 0.1] l_a,
    each tube 0.6 (|r_a - r_b| + l_a + l_b + |h_shaft|) long (so the telescope reaches
    every plate position the arms can reach), tube masses (0.05 to 1) times the size
    scale l_a / 0.4 kg, i_motor4 and i_tool scale^2 (1e-4 to 0.05) kg m^2."""
    rng = np.random.default_rng(seed)
    robots = []
    for name, p in ROBOTS:
        v = ref.unpack(p)
        scale = v["l_a"] / 0.4
        h = rng.uniform(-0.1, 0.1) * v["l_a"]
        tube = 0.6 * (abs(v["r_a"] - v["r_b"]) + v["l_a"] + v["l_b"] + abs(h))
        shaft = (scale ** 2 * rng.uniform(1e-4, 0.05), scale ** 2 * rng.uniform(1e-4, 0.05),
                 scale * rng.uniform(0.05, 1.0), tube, scale * rng.uniform(0.05, 1.0), tube, h)
        robots.append((f"{name}_4axis", tuple(p) + tuple(float(s) for s in shaft)))
    return robots


FOUR_AXIS_ROBOTS = _four_axis_robots()
FOUR_AXIS_IDS = [name for name, _ in FOUR_AXIS_ROBOTS]


@pytest.fixture(params=FOUR_AXIS_ROBOTS, ids=FOUR_AXIS_IDS)
def robot4(request):
    """(name, p4): every canonical four-axis robot in turn (19 parameters)."""
    return request.param


def massless_shaft(p4, i4=1.0):
    """p4 with both tubes massless and i_motor4 + i_tool = i4 (split in halves)."""
    p = list(p4)
    p[12], p[13], p[14], p[16] = 0.5 * i4, 0.5 * i4, 0.0, 0.0
    return tuple(p)


def sample_states4(p4, n, seed):
    """(q, x, qd, qdd), each (n, 4), for four-axis robot p4: the first three columns
    are ``sample_states(None, p4[:12], n, seed)`` (reference FK), q_4 uniform in
    [-pi, pi] with psi = q_4, q_4-dot in [-3, 3] rad/s, q_4-ddot in [-30, 30] rad/s^2."""
    q, x, qd, qdd = sample_states(None, p4[:12], n, seed)
    rng = np.random.default_rng(seed + 104729)
    q4 = rng.uniform(-np.pi, np.pi, size=(n, 1))
    extra = (q4, q4, rng.uniform(-3.0, 3.0, size=(n, 1)), rng.uniform(-30.0, 30.0, size=(n, 1)))
    out = tuple(np.concatenate([a, e], axis=1) for a, e in zip((q, x, qd, qdd), extra))
    for a in out:
        a.setflags(write=False)
    return out


DELTA4_NUMPY_MODEL = ROOT / "generated" / "python" / "delta4_model.py"
#: The kernels of delta4_model.h: name -> (number of 4-vector state arguments,
#: shapes of the outputs for one state).
DELTA4_KERNELS = {
    "ik": (1, ((4,),)), "fk": (1, ((4,),)), "jacobian": (2, ((4, 4),)),
    "jacobian_inverse": (2, ((4, 4),)), "singularity_measures": (2, ((4,),)),
    "jdot_qdot": (3, ((4,),)), "mass_matrix": (2, ((4, 4),)), "coriolis": (3, ((4,),)),
    "coriolis_matrix": (3, ((4, 4),)), "gravity": (2, ((4,),)),
    "inverse_dynamics": (3, ((4,),)), "forward_dynamics": (3, ((4,),)),
    "forearm_force": (3, ((3,),)),
    "control_terms": (2, ((4,), (4, 4), (4, 4), (4,), (4,))),
    "inverse_dynamics_derivatives": (3, ((3, 4, 4),)),
    "forward_dynamics_derivatives": (3, ((3, 4, 4),)),
}


class Delta4Params(ctypes.Structure):
    """struct delta4_params of generated/c/delta4_model.h (field order is the ABI)."""
    _fields_ = [(name, ctypes.c_double) for name in ref.PARAM_NAMES + SHAFT_PARAM_NAMES]


def _wrap4(lib, name):
    n_in, out_shapes = DELTA4_KERNELS[name]
    fn = getattr(lib, "delta4_" + name)
    dbl = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [ctypes.POINTER(Delta4Params)] + [dbl] * (n_in + len(out_shapes))
    fn.restype = ctypes.c_int

    def call(p4, *states):
        params = Delta4Params(*[float(v) for v in p4])
        ins = [np.ascontiguousarray(s, dtype=np.float64).reshape(4) for s in states]
        outs = [np.full(int(np.prod(s)), 12345.0) for s in out_shapes]  # sentinel
        status = fn(ctypes.byref(params), *[a.ctypes.data_as(dbl) for a in ins + outs])
        shaped = tuple(o.reshape(s) for o, s in zip(outs, out_shapes))
        return (shaped if len(shaped) > 1 else shaped[0]), int(status)

    call.__name__ = name
    return call


@pytest.fixture(scope="session")
def model4():
    """generated/python/delta4_model.py (the four-axis Delta)."""
    return load_numpy_model(DELTA4_NUMPY_MODEL, "delta4_model")


@pytest.fixture(scope="session")
def cmodel4(c_library):
    """cmodel4.NAME(p4, *states) -> (out, status) for one state of the delta4_ C kernels."""
    ns = types.SimpleNamespace(lib=c_library, OK=0, UNREACHABLE=1, SINGULAR=2, BAD_INPUT=3)
    for name in DELTA4_KERNELS:
        setattr(ns, name, _wrap4(c_library, name))
    return ns
