"""Build and drive the C controller of ``examples/controller`` (generated/c only).

``replay`` feeds the C loop the measurements and references of a Python run
and returns its torques and the compute time per cycle it measured, so the
two implementations can be compared cycle by cycle.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np

from ..checking.check import STRICT_FLAGS, c_compiler
from ..locations import generated_dir
from .controllers import ReferenceSamples
from .trajectories import JointReference

REPO_DIR = Path(__file__).resolve().parents[3]
EXAMPLE_DIR = REPO_DIR / "examples" / "controller"
GENERATED_C = generated_dir() / "c"
_TIMING = re.compile(r"median (\d+) p05 (\d+) p95 (\d+) max (\d+)")


def build(out: Path) -> Path:
    """Compile the example and the lumped model's kernels (generated/c/delta_model.c,
    the only emitted file it uses) with the strict C99 flags into the executable
    ``out``; a compiler error raises RuntimeError with the compiler's messages."""
    cc = c_compiler()
    if cc is None:
        raise RuntimeError("no C compiler found (tried cc, gcc, clang)")
    sources = [EXAMPLE_DIR / "main.c", EXAMPLE_DIR / "delta_controller.c",
               GENERATED_C / "delta_model.c"]
    cmd = [cc, *STRICT_FLAGS, f"-I{GENERATED_C}", *map(str, sources), "-lm", "-o", str(out)]
    try:
        subprocess.run(cmd, check=True, capture_output=True, text=True)
    except subprocess.CalledProcessError as exc:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{exc.stderr}") from None
    return out


def _ref_rows(ref: JointReference, qd: np.ndarray, k: slice) -> np.ndarray:
    return np.concatenate([ref.q[k], qd[k], ref.qdd[k], ref.x[k], ref.xdd[k]], axis=1)


def replay(exe: Path, p, kp: float, kd: float, q_m: np.ndarray, qd_m: np.ndarray,
           refs: ReferenceSamples, repeats: int = 1) -> tuple[np.ndarray, dict[str, int]]:
    """Run the C loop over the first N cycles of ``refs``: q_m, qd_m (N, 3) are
    the measurements, the PD reference is refs.now with its velocity
    differenced like the measurement (``qd_backward_all``), the feedforward
    reference refs.ahead.  Returns (out (N, 9): tau, tau_ff, tau_fb in N m,
    timing in ns per cycle: median, p05, p95, max over ``repeats`` passes)."""
    n = q_m.shape[0]
    k = slice(0, n)
    rows = np.concatenate([q_m, qd_m, _ref_rows(refs.now, refs.qd_backward_all(), k),
                           _ref_rows(refs.ahead, refs.ahead.qd, k)], axis=1)
    head = " ".join(repr(float(v)) for v in (*p, kp, kd, repeats))
    body = "\n".join(" ".join(repr(float(v)) for v in row) for row in rows)
    try:
        done = subprocess.run([str(exe)], input=head + "\n" + body + "\n", check=True,
                              capture_output=True, text=True)
    except subprocess.CalledProcessError as exc:
        raise RuntimeError(f"{exe} failed (status {exc.returncode}):\n{exc.stderr}") from None
    out = np.array([[float(v) for v in line.split()] for line in done.stdout.splitlines()])
    match = _TIMING.search(done.stderr)
    if out.shape != (n, 9) or match is None:
        raise RuntimeError(f"{exe}: unexpected output ({out.shape}), stderr:\n{done.stderr}")
    timing = dict(zip(("median", "p05", "p95", "max"), map(int, match.groups())))
    return out, timing
