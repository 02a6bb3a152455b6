"""A stereo camera as the thesis's sensor s(x) (Rodriguez 2012, section 3.2.3).

A rectified stereo pair looks straight down (optical axis -z) from ``centre``,
turned by ``yaw`` about its optical axis; in camera coordinates
X_c = cos(yaw) dx + sin(yaw) dy, Y_c = sin(yaw) dx - cos(yaw) dy, Z_c = c_z - z
(m, with dx = x - c_x, dy = y - c_y) the three sensor signals (pixels) are

    s = ( f (X_c + b/2) / Z_c,   f Y_c / Z_c,   f (X_c - b/2) / Z_c )

(left column, row, right column), with focal length f (px) and baseline b (m).
Three signals for three translations make J_s = ds/dx square and invertible
wherever Z_c > 0.  s(x) and J_s(x) are derived symbolically with SymPy, as
the generator derives the robot's kernels, and evaluated through NumPy.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ._checks import check_positive


@lru_cache(maxsize=None)
def _symbolic():
    import sympy as sp  # deferred: only the sensor-space laws need it

    x, y, z, f, b, cx, cy, cz, yaw = sp.symbols("x y z f b c_x c_y c_z yaw", real=True)
    dx, dy = x - cx, y - cy
    xc, yc, zc = sp.cos(yaw) * dx + sp.sin(yaw) * dy, sp.sin(yaw) * dx - sp.cos(yaw) * dy, cz - z
    s = sp.Matrix([f * (xc + b / 2) / zc, f * yc / zc, f * (xc - b / 2) / zc])
    js = s.jacobian(sp.Matrix([x, y, z]))
    args = (x, y, z, f, b, cx, cy, cz, yaw)
    return sp.lambdify(args, list(s), "numpy"), sp.lambdify(args, js.tolist(), "numpy")


@dataclass(frozen=True)
class StereoCamera:
    """focal: f (px); baseline: b (m); centre: optical centre (m, frame {R}),
    looking down; yaw: rotation about the optical axis (rad)."""

    focal: float = 800.0
    baseline: float = 0.12
    centre: tuple[float, float, float] = (0.0, 0.0, 0.0)
    yaw: float = 0.0

    def __post_init__(self) -> None:
        check_positive(self, "focal", unit="px")
        check_positive(self, "baseline", unit="m")

    def _args(self, x):
        x = np.asarray(x, dtype=float)
        if np.any(x[..., 2] >= self.centre[2]):
            raise ValueError("StereoCamera: a point is not below the camera (z >= "
                             f"{self.centre[2]!r} m)")
        return (x[..., 0], x[..., 1], x[..., 2], self.focal, self.baseline, *self.centre,
                self.yaw)

    def signals(self, x) -> np.ndarray:
        """s(x): (..., 3) m -> (..., 3) px."""
        fn, _ = _symbolic()
        args = self._args(x)
        return np.stack(np.broadcast_arrays(*fn(*args)), axis=-1)

    def jacobian(self, x) -> np.ndarray:
        """J_s(x) = ds/dx: (..., 3) m -> (..., 3, 3) px/m."""
        _, fn = _symbolic()
        args = self._args(x)
        rows = fn(*args)
        shape = np.shape(args[0])
        return np.stack([np.stack([np.broadcast_to(np.asarray(e, float), shape) for e in row], -1)
                         for row in rows], -2)

    def position(self, s) -> np.ndarray:
        """x from s (triangulation, the inverse of ``signals``): (..., 3) px -> (..., 3) m."""
        s = np.asarray(s, dtype=float)
        disparity = s[..., 0] - s[..., 2]
        if np.any(disparity <= 0.0):
            raise ValueError("StereoCamera: non-positive disparity, no point in front of the camera")
        zc = self.focal * self.baseline / disparity
        xc = s[..., 0] * zc / self.focal - self.baseline / 2
        yc = s[..., 1] * zc / self.focal
        cx, cy, cz = self.centre
        c, sn = np.cos(self.yaw), np.sin(self.yaw)
        return np.stack([c * xc + sn * yc + cx, sn * xc - c * yc + cy, cz - zc], axis=-1)
