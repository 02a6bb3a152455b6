"""Seeded random states for every contender, prepared with the emitted NumPy model.

q is drawn uniformly, x = fk(q) (generated/python/delta_model.py), and a state
is kept when it is elbows out (s_i . b_i < 0, so ik(fk(q)) = q) and both
singularity measures of the contract exceed a margin; qd, qdd are uniform and
tau = inverse_dynamics(q, qd, qdd), so forward dynamics sees realistic torques.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

Q_RANGE = (-0.6, 1.3)     # rad
QD_MAX = 3.0              # rad/s
QDD_MAX = 30.0            # rad/s^2
SING_MARGIN = 1e-2
_PHI = np.array([0.0, 2.0 * np.pi / 3.0, 4.0 * np.pi / 3.0])


@dataclass(frozen=True)
class States:
    """n states of one robot; arrays of shape (n, 3)."""

    p: tuple[float, ...]
    q: np.ndarray
    x: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray

    @property
    def n(self) -> int:
        return len(self.q)

    def write(self, path: Path) -> Path:
        """Binary file of the C harness: n, p[12], then q, x, qd, qdd, tau (doubles)."""
        head = np.array([float(self.n), *self.p], dtype=np.float64)
        body = [np.ascontiguousarray(a, dtype=np.float64).ravel()
                for a in (self.q, self.x, self.qd, self.qdd, self.tau)]
        np.concatenate([head, *body]).tofile(path)
        return path


def margins(p, q, x) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(s_i . b_i / (l_a l_b) per arm, |det S| / l_b^3) from the conventions' geometry."""
    r_a, r_b, l_a, l_b = p[:4]
    rho = (r_a - r_b) + l_a * np.cos(q)
    centres = np.stack([rho * np.cos(_PHI), rho * np.sin(_PHI), -l_a * np.sin(q)], axis=-1)
    s = x[..., None, :] - centres
    b = np.stack([l_a * np.sin(q) * np.cos(_PHI), l_a * np.sin(q) * np.sin(_PHI),
                  l_a * np.cos(q)], axis=-1)
    sb = np.sum(s * b, axis=-1) / (l_a * l_b)
    return sb, np.abs(np.linalg.det(s)) / l_b ** 3, s


def sample(model, p, n: int, seed: int = 20261213) -> States:
    """n valid states of robot p (raises if the workspace is too thin to find them)."""
    rng = np.random.default_rng(seed)
    kept_q, kept_x, have = [], [], 0
    for _ in range(100):
        q = rng.uniform(*Q_RANGE, size=(2 * n + 64, 3))
        with np.errstate(all="ignore"):
            x = model.fk(p, q)
            sb, det, _ = margins(p, q, x)
            keep = (np.isfinite(x).all(axis=-1) & np.all(sb < -SING_MARGIN, axis=-1)
                    & (det > SING_MARGIN))
        kept_q.append(q[keep])
        kept_x.append(x[keep])
        have += int(keep.sum())
        if have >= n:
            break
    if have < n:
        raise RuntimeError(f"found only {have} of {n} valid states")
    q, x = np.concatenate(kept_q)[:n], np.concatenate(kept_x)[:n]
    qd = rng.uniform(-QD_MAX, QD_MAX, size=(n, 3))
    qdd = rng.uniform(-QDD_MAX, QDD_MAX, size=(n, 3))
    tau = model.inverse_dynamics(p, q, qd, qdd)
    if not np.isfinite(tau).all():
        raise RuntimeError("inverse dynamics is not finite on a sampled state")
    return States(tuple(float(v) for v in p), q, x, qd, qdd, tau)
