"""Where in a preset's workspace to run the benchmarks.

A horizontal disc at height z is usable when every point of it (sampled on
rings) has an inverse kinematics solution, finite J and J^-1, and a
condition number of J no worse than ``cond_max`` times the best one found at
the centre line.  ``usable_disc`` scans z, keeps the heights whose usable
radius is at least ``keep`` times the largest, and returns the middle one of
those: the widest disc itself lies at the top edge of the workspace, where a
few centimetres up already meet the arms' singularity.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import numpy as np


@dataclass(frozen=True)
class WorkspaceProbe:
    """Scan settings.  z_steps heights between the lowest and highest plate
    positions on the centre line, radii up to l_a + l_b in radius_steps, each
    ring sampled at ring_points angles; cond_max: allowed condition number of
    J relative to the best on the centre line (1)."""

    z_steps: int = 40
    radius_steps: int = 60
    ring_points: int = 36
    cond_max: float = 3.0
    keep: float = 0.8

    def __post_init__(self) -> None:
        for name in ("z_steps", "radius_steps", "ring_points"):
            if getattr(self, name) < 2:
                raise ValueError(f"WorkspaceProbe.{name} = {getattr(self, name)!r}: must be >= 2")
        if not self.cond_max > 1.0:
            raise ValueError(f"WorkspaceProbe.cond_max = {self.cond_max!r}: must be > 1")
        if not 0.0 < self.keep <= 1.0:
            raise ValueError(f"WorkspaceProbe.keep = {self.keep!r}: must be in (0, 1]")


def _conditioning(model: ModuleType, p, x: np.ndarray) -> np.ndarray:
    """cond(J) at plate positions x (..., 3); inf where unreachable or singular."""
    q = model.ik(p, x)
    jac = model.jacobian(p, q, x)
    ok = np.all(np.isfinite(jac), axis=(-2, -1)) & np.all(
        np.isfinite(model.jacobian_inverse(p, q, x)), axis=(-2, -1))
    with np.errstate(all="ignore"):
        cond = np.linalg.cond(np.where(ok[..., None, None], jac, np.eye(3)))
    return np.where(ok, cond, np.inf)


def usable_disc(model: ModuleType, p, probe: WorkspaceProbe = WorkspaceProbe()
                ) -> tuple[float, float]:
    """(z, radius) in m: the middle of the heights whose usable disc (centred on
    the z axis) is at least ``probe.keep`` times the widest, and its radius.
    ValueError when there is no usable disc at any height."""
    la, lb = float(p[2]), float(p[3])
    zs = -np.linspace(0.02 * lb, la + lb, 4 * probe.z_steps)
    axis = np.stack([np.zeros_like(zs), np.zeros_like(zs), zs], -1)
    c_axis = _conditioning(model, p, axis)
    if not np.any(np.isfinite(c_axis)):
        raise ValueError("no reachable, non-singular plate position on the z axis")
    best = float(np.min(c_axis))
    ok_axis = c_axis <= probe.cond_max * best
    z_grid = np.linspace(zs[ok_axis].max(), zs[ok_axis].min(), probe.z_steps)
    radii = np.linspace(0.0, la + lb, probe.radius_steps)[1:]
    ang = np.linspace(0.0, 2 * np.pi, probe.ring_points, endpoint=False)
    ring = np.stack([np.cos(ang), np.sin(ang)], -1)               # (A, 2)
    pts = np.zeros((z_grid.size, radii.size, ang.size, 3))
    pts[..., :2] = radii[None, :, None, None] * ring[None, None]
    pts[..., 2] = z_grid[:, None, None]
    good = np.all(_conditioning(model, p, pts) <= probe.cond_max * best, axis=-1)  # (Z, R)
    # usable radius at each z: the last radius before the first bad ring
    first_bad = np.where(np.all(good, axis=1), radii.size, np.argmin(good, axis=1))
    r_usable = np.where(first_bad > 0, radii[np.maximum(first_bad - 1, 0)], 0.0)
    if not r_usable.max() > 0.0:
        raise ValueError("usable radius = 0.0 m: the workspace probe found no disc (no ring "
                         f"of radius {radii[0]:.3g} m about the z axis is reachable and "
                         "well-conditioned at any height)")
    wide = np.flatnonzero(r_usable >= probe.keep * r_usable.max())
    k = int(wide[wide.size // 2])
    return float(z_grid[k]), float(r_usable[k])


def benchmark_scale(radius: float, width: float = 0.305, height: float = 0.025,
                    margin: float = 0.9) -> float:
    """Factor (<= 1) by which the pick-and-place cycle is shrunk so that its
    across move (width) fits inside margin * the usable disc diameter; the
    height is scaled with it.  1.0 when the full 305 mm cycle fits."""
    if not radius > 0.0:
        raise ValueError(f"usable radius = {radius!r} m: the workspace probe found no disc")
    return float(min(1.0, margin * 2.0 * radius / width))
