"""Klipper's linear-delta kinematics, written from its formulas: an independent reference.

Klipper (klippy/kinematics/delta.py and chelper/kin_delta.c) works in its own
frame (z up from the bed, tower angles from +x counter-clockwise) and in
millimetres.  Tower k stands at t_k = R (cos theta_k, sin theta_k), R the
delta_radius, and carries a carriage whose stepper position is

    s_k = sqrt(L_k^2 - (t_kx - x)^2 - (t_ky - y)^2) + z              (inverse)

for the toolhead at (x, y, z) and arm L_k.  The forward direction intersects
the three spheres of radius L_k about (t_kx, t_ky, s_k) (klippy/mathutil.py,
trilateration): in the frame ex = (c2 - c1)/|c2 - c1|, ey the unit part of
c3 - c1 normal to ex, ez = ex x ey, the point is
c1 + u ex + v ey + w ez with

    u = (L1^2 - L2^2 + d^2) / (2 d),  d = |c2 - c1|,
    v = (L1^2 - L3^2 + i^2 + j^2) / (2 j) - u i / j,  i = ex.(c3 - c1), j = ey.(c3 - c1),
    w = -sqrt(L1^2 - u^2 - v^2)                                       (forward)

(the negative root along ez, which is below the carriages for towers A, B, C
counter-clockwise).  Nothing here comes from deltagen.  Vectorised over
leading axes; NaN where a state has no solution.
"""

from __future__ import annotations

import numpy as np

DEFAULT_ANGLES_DEG = (210.0, 330.0, 90.0)


def towers(delta_radius: float, angles_deg=DEFAULT_ANGLES_DEG) -> np.ndarray:
    """Tower positions (3, 2), mm."""
    a = np.radians(np.asarray(angles_deg, dtype=float))
    return delta_radius * np.stack([np.cos(a), np.sin(a)], axis=-1)


def stepper_positions(tower_xy, arms, xyz) -> np.ndarray:
    """Stepper positions s (..., 3) mm of towers A, B, C for the toolhead at xyz (..., 3) mm."""
    xyz = np.asarray(xyz, dtype=float)
    dx = tower_xy[:, 0] - xyz[..., None, 0]
    dy = tower_xy[:, 1] - xyz[..., None, 1]
    with np.errstate(invalid="ignore"):
        return np.sqrt(np.asarray(arms, dtype=float) ** 2 - dx ** 2 - dy ** 2) + xyz[..., None, 2]


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def toolhead_position(tower_xy, arms, steppers) -> np.ndarray:
    """The toolhead (..., 3) mm at stepper positions s (..., 3) mm: Klipper's
    trilateration, the root along -ez."""
    s = np.asarray(steppers, dtype=float)
    arms2 = np.asarray(arms, dtype=float) ** 2
    c = np.concatenate([np.broadcast_to(tower_xy, s.shape[:-1] + (3, 2)), s[..., None]], axis=-1)
    c21, c31 = c[..., 1, :] - c[..., 0, :], c[..., 2, :] - c[..., 0, :]
    d = np.linalg.norm(c21, axis=-1)
    ex = c21 / d[..., None]
    i = np.sum(ex * c31, axis=-1)
    ey = _unit(c31 - i[..., None] * ex)
    ez = np.cross(ex, ey)
    j = np.sum(ey * c31, axis=-1)
    u = (arms2[0] - arms2[1] + d ** 2) / (2.0 * d)
    v = (arms2[0] - arms2[2] + i ** 2 + j ** 2) / (2.0 * j) - u * i / j
    with np.errstate(invalid="ignore"):
        w = -np.sqrt(arms2[0] - u ** 2 - v ** 2)
    return c[..., 0, :] + u[..., None] * ex + v[..., None] * ey + w[..., None] * ez
