"""Checks of emitted code: strict C99 compile, and a finite-difference self-check.

The self-check evaluates the emitted NumPy module on seeded random states of
a robot and compares J, J^-1 and J-dot q-dot with central differences of the
emitted FK (Codourey's numeric method, eq. 3-4, with central differences).
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path
from types import ModuleType

import numpy as np

from .runtime import load_module

STRICT_FLAGS = ("-std=c99", "-pedantic", "-Wall", "-Wextra", "-Wconversion", "-Werror", "-O2")


def c_compiler() -> str | None:
    """The C compiler on PATH (cc, gcc or clang), or None."""
    return next((c for c in ("cc", "gcc", "clang") if shutil.which(c)), None)


def compile_strict(c_dir: Path, output: Path, extra_flags: tuple[str, ...] = ()) -> Path:
    """Compile every .c of ``c_dir`` with the strict flags into the shared library ``output``."""
    cc = c_compiler()
    if cc is None:
        raise RuntimeError("no C compiler found (tried cc, gcc, clang)")
    sources = sorted(str(p) for p in c_dir.glob("*.c"))
    cmd = [cc, *STRICT_FLAGS, *extra_flags, "-fPIC", "-shared", *sources,
           "-o", str(output), "-lm"]
    result = subprocess.run(cmd, capture_output=True, text=True, cwd=output.parent)
    if result.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{result.stderr}")
    return output


def compile_check(c_dir: Path) -> None:
    """Raise with the compiler's messages unless ``c_dir`` builds as strict C99."""
    with tempfile.TemporaryDirectory() as tmp:
        compile_strict(c_dir, Path(tmp) / "libcheck.so")


def sample_states(mod: ModuleType, p: tuple[float, ...], n: int, seed: int):
    """Seeded (q, x, qd) with a valid FK, drawn in q in [-0.5, 1.2] rad."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-0.5, 1.2, size=(4 * n, 3))
    x, status = mod.fk_with_status(p, q)
    keep = status == mod.OK
    q, x = q[keep][:n], x[keep][:n]
    qd = rng.uniform(-3.0, 3.0, size=q.shape)
    return q, x, qd


def fd_self_check(mod: ModuleType, p: tuple[float, ...], n: int = 200,
                  seed: int = 20261213) -> dict[str, float]:
    """Worst relative errors of J, J^-1 J - 1 and J-dot q-dot against differences of FK."""
    q, x, qd = sample_states(mod, p, n, seed)
    h = 1e-6
    jac = mod.jacobian(p, q, x)
    cols = [(mod.fk(p, q + h * e) - mod.fk(p, q - h * e)) / (2 * h) for e in np.eye(3)]
    jac_fd = np.stack(cols, axis=-1)
    scale = np.abs(jac).max(axis=(-2, -1), keepdims=True)
    err_j = float(np.max(np.abs(jac - jac_fd) / scale))
    eye = mod.jacobian_inverse(p, q, x) @ jac
    err_inv = float(np.max(np.abs(eye - np.eye(3))))
    ht = 1e-4
    acc_fd = (mod.fk(p, q + ht * qd) - 2 * x + mod.fk(p, q - ht * qd)) / ht ** 2
    acc = mod.jdot_qdot(p, q, x, qd)
    err_a = float(np.max(np.abs(acc - acc_fd)) / np.max(np.abs(acc)))
    return {"states": float(len(q)), "J vs FD(fk)": err_j, "J^-1 J - I": err_inv,
            "Jdot qdot vs FD(fk)": err_a}
