"""Geometric plate paths X(s) for the cycle-time problem, with X'(s) and X''(s).

A path is a chain of pieces over s in [0, length] (m of arc length, or of chord
length for a spline).  ``evaluate(s, side)`` returns X, X' = dX/ds, X'' =
d^2X/ds^2, each (N, 3); at a joint between pieces X and X' are continuous and
X'' may jump, ``side`` picks the piece after ('right') or before ('left').

The rating cycle's leg (``rating_leg``): from rest at the pick point, ``height``
up, ``width`` across, ``height`` down to rest at the place point, in the
vertical plane of the across move.  Corner rule: each of the four corners is a
quarter circle of radius ``height / 2`` (12.5 mm for the 25 mm cycle), tangent
to both sides, so the path is C^1 with straight vertical runs of ``height / 2``
and a straight across run of ``width - height``.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Line:
    """X(s) = start + s direction, s in [0, length]; direction a unit vector."""

    start: np.ndarray
    direction: np.ndarray
    length: float

    def evaluate(self, s):
        n = s.size
        return (self.start + s[:, None] * self.direction, np.tile(self.direction, (n, 1)),
                np.zeros((n, 3)))


@dataclass(frozen=True)
class Arc:
    """X(s) = centre + r (cos phi e1 + sin phi e2), phi = s / r in [0, angle];
    e1 from the centre to the start, e2 the direction of travel at the start."""

    centre: np.ndarray
    radius: float
    e1: np.ndarray
    e2: np.ndarray
    angle: float

    @property
    def length(self) -> float:
        return self.radius * self.angle

    def evaluate(self, s):
        phi = s[:, None] / self.radius
        c, sn = np.cos(phi), np.sin(phi)
        x = self.centre + self.radius * (c * self.e1 + sn * self.e2)
        d1 = -sn * self.e1 + c * self.e2
        d2 = -(c * self.e1 + sn * self.e2) / self.radius
        return x, d1, d2


@dataclass(frozen=True)
class CubicPiece:
    """X(s) = c0 + c1 s + c2 s^2 + c3 s^3 (each (3,)), s in [0, length]."""

    coeffs: np.ndarray  # (4, 3)
    length: float

    def evaluate(self, s):
        c0, c1, c2, c3 = self.coeffs
        s = s[:, None]
        return (c0 + s * (c1 + s * (c2 + s * c3)), c1 + s * (2 * c2 + 3 * s * c3),
                2 * c2 + 6 * s * c3)


@dataclass(frozen=True)
class PlatePath:
    """A chain of pieces; ``breaks`` (K+1,) are the s where each piece begins and
    the total length at the end."""

    pieces: tuple
    reverse: bool = False

    @property
    def breaks(self) -> np.ndarray:
        return np.concatenate([[0.0], np.cumsum([p.length for p in self.pieces])])

    @property
    def length(self) -> float:
        return float(self.breaks[-1])

    def reversed(self) -> "PlatePath":
        """The same curve run from its end to its start."""
        return PlatePath(self.pieces, not self.reverse)

    def evaluate(self, s, side: str = "right"):
        """(X, X', X'') at path coordinates s (N,), each (N, 3), m, 1, 1/m."""
        s = np.asarray(s, dtype=float).reshape(-1)
        length = self.length
        if self.reverse:
            s = length - s
            side = "left" if side == "right" else "right"
        s = np.clip(s, 0.0, length)
        brk = self.breaks
        k = np.clip(np.searchsorted(brk, s, side=side) - 1, 0, len(self.pieces) - 1)
        x, d1, d2 = (np.empty((s.size, 3)) for _ in range(3))
        for j, piece in enumerate(self.pieces):
            m = k == j
            if np.any(m):
                x[m], d1[m], d2[m] = piece.evaluate(s[m] - brk[j])
        return (x, -d1, d2) if self.reverse else (x, d1, d2)


def rating_leg(pick, heading: float = 0.0, width: float = 0.305,
               height: float = 0.025) -> PlatePath:
    """Pick -> place of the rating cycle (m; heading: rad from x, the across
    direction), corners rounded to quarter circles of radius height / 2."""
    p0 = np.asarray(pick, dtype=float)
    u = np.array([np.cos(heading), np.sin(heading), 0.0])
    ez = np.array([0.0, 0.0, 1.0])
    r = height / 2.0
    rise = height - r
    pieces = (
        Line(p0, ez, rise),
        Arc(p0 + rise * ez + r * u, r, -u, ez, np.pi / 2),
        Line(p0 + height * ez + r * u, u, width - 2 * r),
        Arc(p0 + (width - r) * u + rise * ez, r, ez, u, np.pi / 2),
        Line(p0 + width * u + rise * ez, -ez, rise),
    )
    return PlatePath(pieces)


def spline_path(points) -> PlatePath:
    """The natural cubic spline through plate points (n >= 2, (n, 3), m) in chord-
    length parameter: C^2, X'' = 0 at both ends.  Consecutive points must differ."""
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 2:
        raise ValueError(f"path: need at least 2 points of 3 coordinates, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError(f"path: point {int(np.argmax(~np.isfinite(pts).all(1)))} is not finite")
    h = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    if np.any(h <= 0.0):
        k = int(np.argmax(h <= 0.0))
        raise ValueError(f"path: points {k} and {k + 1} coincide")
    m = _natural_second_derivatives(pts, h)
    pieces = []
    for i, hi in enumerate(h):
        c2, c3 = m[i] / 2.0, (m[i + 1] - m[i]) / (6.0 * hi)
        c1 = (pts[i + 1] - pts[i]) / hi - hi * (2.0 * m[i] + m[i + 1]) / 6.0
        pieces.append(CubicPiece(np.stack([pts[i], c1, c2, c3]), float(hi)))
    return PlatePath(tuple(pieces))


def _natural_second_derivatives(pts: np.ndarray, h: np.ndarray) -> np.ndarray:
    """Second derivatives (n, 3) of the natural spline: the tridiagonal system
    h_{i-1} m_{i-1} + 2 (h_{i-1} + h_i) m_i + h_i m_{i+1} = 6 (d_i - d_{i-1}),
    m_0 = m_{n-1} = 0, solved by the Thomas algorithm."""
    n = pts.shape[0]
    m = np.zeros((n, 3))
    if n < 3:
        return m
    d = np.diff(pts, axis=0) / h[:, None]
    rhs = 6.0 * np.diff(d, axis=0)
    diag = 2.0 * (h[:-1] + h[1:])
    lower, upper = h[:-1].copy(), h[1:].copy()
    for i in range(1, n - 2):
        w = lower[i] / diag[i - 1]
        diag[i] -= w * upper[i - 1]
        rhs[i] -= w * rhs[i - 1]
    sol = np.empty_like(rhs)
    sol[-1] = rhs[-1] / diag[-1]
    for i in range(n - 4, -1, -1):
        sol[i] = (rhs[i] - upper[i] * sol[i + 1]) / diag[i]
    m[1:-1] = sol
    return m


def read_path_csv(path: str | Path) -> np.ndarray:
    """Plate points (n, 3) in m from a CSV file: one point x,y,z a row, pick first,
    place last; a first row that is not numeric is taken as a header."""
    path = Path(path)
    rows = []
    with path.open(encoding="utf-8", newline="") as fh:
        for k, row in enumerate(csv.reader(fh)):
            if not row or all(not c.strip() for c in row):
                continue
            try:
                values = [float(c) for c in row]
            except ValueError:
                if k == 0:
                    continue
                raise ValueError(f"{path}: row {k + 1} = {row!r}: not three numbers") from None
            if len(values) != 3:
                raise ValueError(f"{path}: row {k + 1} has {len(values)} values, need x,y,z (m)")
            rows.append(values)
    if len(rows) < 2:
        raise ValueError(f"{path}: need at least 2 plate points (x,y,z in m), found {len(rows)}")
    return np.asarray(rows)
