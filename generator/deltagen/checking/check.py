"""Checks of emitted code: strict C99 compile, and a finite-difference self-check.

The self-check evaluates the emitted NumPy module on seeded random states of
a robot and compares J, J^-1 and J-dot q-dot with central differences of the
emitted FK (Codourey's numeric method, eq. 3-4, with central differences).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

import numpy as np

from .runtime import family_of, load_module

STRICT_FLAGS = ("-std=c99", "-pedantic", "-Wall", "-Wextra", "-Wconversion", "-Werror", "-O2")


def c_compiler() -> str | None:
    """The C compiler on PATH (cc, gcc or clang), or None."""
    return next((c for c in ("cc", "gcc", "clang") if shutil.which(c)), None)


def _compile_objects(cc: str, sources: list[Path], out_dir: Path,
                     extra_flags: tuple[str, ...] = ()) -> list[Path]:
    """Each source compiled with the strict flags to ``out_dir/<stem>.o``, one compiler
    process per file, run concurrently; raise with the compiler's messages on failure."""
    objects = [out_dir / f"{src.stem}.o" for src in sources]
    cmds = [[cc, *STRICT_FLAGS, *extra_flags, "-fPIC", "-c", str(src.resolve()), "-o", str(obj)]
            for src, obj in zip(sources, objects)]
    with ThreadPoolExecutor(max_workers=min(len(cmds), os.cpu_count() or 1) or 1) as pool:
        results = list(pool.map(lambda c: subprocess.run(c, capture_output=True, text=True),
                                cmds))
    failed = [(c, r) for c, r in zip(cmds, results) if r.returncode != 0]
    if failed:
        raise RuntimeError("\n".join(f"{' '.join(c)} failed:\n{r.stderr}" for c, r in failed))
    return objects


def _compiler() -> str:
    cc = c_compiler()
    if cc is None:
        raise RuntimeError("no C compiler found (tried cc, gcc, clang)")
    return cc


def compile_strict(c_dir: Path, output: Path, extra_flags: tuple[str, ...] = (),
                   sources: list[Path] | None = None) -> Path:
    """Compile ``sources`` (default: every .c of ``c_dir``) with the strict flags,
    concurrently, and link them into the shared library ``output``."""
    cc = _compiler()
    sources = sorted(c_dir.glob("*.c")) if sources is None else sources
    objects = _compile_objects(cc, sources, output.parent, extra_flags)
    cmd = [cc, *extra_flags, "-shared", *map(str, objects), "-o", str(output), "-lm"]
    result = subprocess.run(cmd, capture_output=True, text=True, cwd=output.parent)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{result.stderr}")
    return output


def compile_check(c_dir: Path) -> None:
    """Raise with the compiler's messages unless every .c of ``c_dir`` compiles as strict
    C99 (one compiler process per file, run concurrently)."""
    with tempfile.TemporaryDirectory() as tmp:
        _compile_objects(_compiler(), sorted(c_dir.glob("*.c")), Path(tmp))


#: Smallest accepted singularity measures (both kinds, and the spread of fk's
#: sphere centres) of a checked state: near a singularity the kernels amplify
#: round-off by ~1/measure^2, which the 1e-12 limit of the C-against-NumPy
#: table would report as a discrepancy of the kernels themselves (at 1e-2 the
#: amplification is ~1e4 of eps).
SING_MARGIN = 1e-2


def _centres_spread(p: tuple[float, ...], q: np.ndarray) -> np.ndarray:
    """|a x b|^2 / (|a|^2 |b|^2) of fk's sphere centres P_i = Rz(phi_i) [r_a - r_b +
    l_a cos q_i, 0, -l_a sin q_i] (a = P_2 - P_1, b = P_3 - P_1): near 0 the three
    centres are nearly collinear and fk amplifies round-off."""
    phi = np.radians([0.0, 120.0, 240.0])
    rho = p[0] - p[1] + p[2] * np.cos(q)
    pts = np.stack([rho * np.cos(phi), rho * np.sin(phi), -p[2] * np.sin(q)], axis=-1)
    a, b = pts[..., 1, :] - pts[..., 0, :], pts[..., 2, :] - pts[..., 0, :]
    cross = np.sum(np.cross(a, b) ** 2, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return cross / (np.sum(a * a, axis=-1) * np.sum(b * b, axis=-1))


def sample_states(mod: ModuleType, p: tuple[float, ...], n: int, seed: int):
    """Seeded (q, x, qd): q in [-0.5, 1.2] rad with a valid FK, both singularity
    measures and the spread of fk's sphere centres above SING_MARGIN (up to n
    states; fewer where the robot has few).  A linear Delta's module
    (``runtime.family_of``) gets ``sample_linear_states``."""
    if family_of(mod) == "linear":
        return sample_linear_states(mod, p, n, seed)
    rng = np.random.default_rng(seed)
    q = rng.uniform(-0.5, 1.2, size=(8 * n, 3))
    if family_of(mod) == "four_axis":  # q_4 in [-pi, pi], psi = q_4
        q = np.concatenate([q, rng.uniform(-np.pi, np.pi, size=(8 * n, 1))], axis=-1)
    x, status = mod.fk_with_status(p, q)
    mu, mu_status = mod.singularity_measures_with_status(p, q, np.where(np.isnan(x), 0.0, x))
    with np.errstate(invalid="ignore"):
        far = (np.all(mu[..., :2] > SING_MARGIN, axis=-1)
               & (_centres_spread(p[:12], q[..., :3]) > SING_MARGIN))
    keep = (status == mod.OK) & (mu_status == mod.OK) & far
    q, x = q[keep][:n], x[keep][:n]
    qd = rng.uniform(-3.0, 3.0, size=q.shape)
    return q, x, qd


def sample_linear_states(mod: ModuleType, p: tuple[float, ...], n: int, seed: int):
    """Seeded (q, x, qd) of a linear Delta: plate positions uniform in a disc of
    radius l_b - |r_a - r_b| about the axis (heights in [-l_b, l_b]), q = ik(x),
    kept where ik succeeds and both singularity measures exceed SING_MARGIN;
    q-dot uniform in [-0.5, 0.5] m/s."""
    rng = np.random.default_rng(seed)
    l_b, reach = p[2], p[2] - abs(p[0] - p[1])
    m = 8 * n
    radius, angle = reach * np.sqrt(rng.uniform(size=m)), rng.uniform(0, 2 * np.pi, m)
    x = np.stack([radius * np.cos(angle), radius * np.sin(angle),
                  rng.uniform(-l_b, l_b, m)], axis=-1)
    q, status = mod.ik_with_status(p, x)
    mu, mu_status = mod.singularity_measures_with_status(p, np.where(np.isnan(q), 0.0, q), x)
    with np.errstate(invalid="ignore"):
        keep = (status == mod.OK) & (mu_status == mod.OK) & np.all(mu[..., :2] > SING_MARGIN,
                                                                    axis=-1)
    q, x = q[keep][:n], x[keep][:n]
    return q, x, rng.uniform(-0.5, 0.5, size=q.shape)


def fd_self_check(mod: ModuleType, p: tuple[float, ...], n: int = 200,
                  seed: int = 20261213) -> dict[str, float]:
    """Worst relative errors of J, J^-1 J - 1 and J-dot q-dot against differences of FK
    (states of 3 or, for the four-axis Delta, 4 entries)."""
    q, x, qd = sample_states(mod, p, n, seed)
    h = 1e-6
    jac = mod.jacobian(p, q, x)
    size = q.shape[-1]
    cols = [(mod.fk(p, q + h * e) - mod.fk(p, q - h * e)) / (2 * h) for e in np.eye(size)]
    jac_fd = np.stack(cols, axis=-1)
    scale = np.abs(jac).max(axis=(-2, -1), keepdims=True)
    err_j = float(np.max(np.abs(jac - jac_fd) / scale))
    eye = mod.jacobian_inverse(p, q, x) @ jac
    err_inv = float(np.max(np.abs(eye - np.eye(size))))
    ht = 1e-4
    acc_fd = (mod.fk(p, q + ht * qd) - 2 * x + mod.fk(p, q - ht * qd)) / ht ** 2
    acc = mod.jdot_qdot(p, q, x, qd)
    err_a = float(np.max(np.abs(acc - acc_fd)) / np.max(np.abs(acc)))
    return {"states": float(len(q)), "J vs FD(fk)": err_j, "J^-1 J - I": err_inv,
            "Jdot qdot vs FD(fk)": err_a}


#: Relative difference (to each kernel's largest output) accepted per precision:
#: double, the same expressions with CSE in another order (a few ulps); float,
#: single-precision round-off 6e-8 amplified at most ~1e3 by the conditioning of
#: states SING_MARGIN away from the singularities.
C_LIMITS = {"double": 1e-12, "float": 1e-4}
_TITLE = re.compile(r"^ \* (.+): kernels under the prefix `(\w+)_`\.$", re.M)
SINGLE = " (single precision)"


@dataclass(frozen=True)
class EmittedModel:
    """One C model of an output folder: its prefix, precision ('double' or 'float')
    and the NumPy module it is checked against (for a float model, the module of
    its double twin: the model of the same title)."""

    prefix: str
    precision: str
    header: Path
    module: Path


def emitted_models(out_dir: Path) -> list[EmittedModel]:
    """Every C model (header) of ``out_dir/c`` with its NumPy reference; ValueError
    for a header whose reference is missing (nothing is skipped silently)."""
    heads = {}
    for header in sorted((Path(out_dir) / "c").glob("*.h")):
        match = _TITLE.search(header.read_text(encoding="utf-8"))
        if match:
            heads[header] = match.groups()
    stems = {title: h.stem for h, (title, _) in heads.items() if not title.endswith(SINGLE)}
    models = []
    for header, (title, prefix) in heads.items():
        precision = "float" if title.endswith(SINGLE) else "double"
        stem = stems.get(title.removesuffix(SINGLE)) if precision == "float" else header.stem
        module = Path(out_dir) / "python" / f"{stem}.py"
        if stem is None or not module.is_file():
            raise ValueError(f"{header}: no emitted NumPy module to check it against "
                             f"(looked for {module if stem else 'a double model ' + repr(title)})")
        models.append(EmittedModel(prefix, precision, header, module))
    return models


def _ctypes_params(p: tuple[float, ...], ctype):
    import ctypes

    class Params(ctypes.Structure):
        _fields_ = [(f"p{k}", ctype) for k in range(len(p))]
    return Params(*p)


def c_library(c_dir: Path, tmp: Path, prefixes: tuple[str, ...] | None = None):
    """The .c of ``c_dir`` (every one, or those of the models ``prefixes``, e.g.
    ("delta_linear",) for delta_linear_model.c) compiled with the strict flags
    into tmp, loaded (ctypes)."""
    import ctypes

    sources = None if prefixes is None else [c_dir / f"{p}_model.c" for p in prefixes]
    return ctypes.CDLL(str(compile_strict(c_dir, Path(tmp) / "libcheck.so",
                                          sources=sources)))


def c_vs_numpy(c_dir: Path, mod: ModuleType, prefix: str, p: tuple[float, ...],
               n: int = 200, seed: int = 20261213, precision: str = "double",
               lib=None) -> dict[str, float]:
    """Worst relative difference, C batch kernel against NumPy, per kernel of ``mod``.

    The model's C (``c_dir/<prefix>_model.c``) is compiled with the strict flags (or
    ``lib`` is used);
    states are seeded and valid (fk succeeds); every kernel of the module with a
    ``_with_status`` companion is compared on the same states, relative to its
    largest output over the states.  precision 'float': the C kernels get the
    parameters and states rounded to float, NumPy the same rounded values in
    double, so the difference is the float arithmetic alone.  A kernel that
    cannot be called (an unknown input) gets NaN: it fails every limit.
    """
    import ctypes
    import inspect

    dtype, ctype = ((np.float32, ctypes.c_float) if precision == "float"
                    else (np.float64, ctypes.c_double))
    q, x, qd = sample_states(mod, p, n, seed)
    qdd = np.random.default_rng(seed + 1).uniform(-30.0, 30.0, size=q.shape)
    pool = {"q": q, "x": x, "qd": qd, "qdd": qdd}
    pool["tau"] = mod.inverse_dynamics(p, q, qd, pool["qdd"])
    p_c = tuple(float(v) for v in np.asarray(p, dtype=dtype))
    pool = {k: np.ascontiguousarray(v, dtype=dtype) for k, v in pool.items()}
    names = sorted(n[:-12] for n in dir(mod) if n.endswith("_with_status"))
    with tempfile.TemporaryDirectory() as tmp:
        lib = lib if lib is not None else c_library(c_dir, Path(tmp), (prefix,))
        params = _ctypes_params(p_c, ctype)
        worst = {}
        for name in names:
            args = list(inspect.signature(getattr(mod, name)).parameters)[1:]
            if not set(args) <= set(pool):
                worst[name] = float("nan")
                continue
            ins = [pool[a] for a in args]
            result = getattr(mod, name)(p_c, *[a.astype(np.float64) for a in ins])
            # a fused kernel (control_terms) returns a tuple: one C array per output
            refs = [np.asarray(r).reshape(len(q), -1)
                    for r in (result if isinstance(result, tuple) else (result,))]
            outs = [np.full(r.shape, np.nan, dtype=dtype) for r in refs]
            fn = getattr(lib, f"{prefix}_{name}_batch")
            fn(ctypes.byref(params), ctypes.c_size_t(len(q)),
               *[ctypes.c_void_p(a.ctypes.data) for a in ins + outs])
            # relative to each output's largest value over the states (a per-state
            # scale would blow up where an output passes through zero)
            worst[name] = max(float(np.max(np.abs(out - ref)) / max(float(np.abs(ref).max()),
                                                                    1e-300))
                              for out, ref in zip(outs, refs))
    return worst
