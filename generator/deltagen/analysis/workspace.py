"""The reachable workspace of a robot, sampled on a grid, with its conditioning.

Every grid point is a plate position; it is reachable when ``ik`` succeeds.
There ``singularity_measures`` gives the distance to the serial (type 1)
singularity, which bounds the workspace, to the parallel (type 2) one, and
1/cond_F(J).  All lengths in m.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import numpy as np

from ..description.params import RobotParams

#: A state counts as near a singularity when its measure is below this.
NEAR_SINGULAR = 0.05


@dataclass(frozen=True)
class WorkspaceGrid:
    """Grid settings: points per axis in x and y (square, centred) and in z.

    The default, 41 points on every axis, is the one of ``deltagen workspace``
    and of the report, so both print the same volume and heights.
    """

    n_xy: int = 41
    n_z: int = 41

    def __post_init__(self) -> None:
        for name in ("n_xy", "n_z"):
            if getattr(self, name) < 3:
                raise ValueError(f"WorkspaceGrid.{name} = {getattr(self, name)!r}: must be >= 3")


@dataclass(frozen=True)
class WorkspaceMap:
    """Grid axes (m), reachability and measures on the (n_z, n_xy, n_xy) grid (NaN outside)."""

    xs: np.ndarray
    ys: np.ndarray
    zs: np.ndarray
    reachable: np.ndarray
    serial: np.ndarray
    parallel: np.ndarray
    inv_cond: np.ndarray

    @property
    def cell_volume(self) -> float:
        return float((self.xs[1] - self.xs[0]) * (self.ys[1] - self.ys[0])
                     * (self.zs[1] - self.zs[0]))

    def summary(self) -> dict[str, float]:
        """Reachable volume (m^3, cells times cell volume), its z range (m: the lowest and
        highest grid planes holding a reachable point), the grid steps (m), the share
        of reachable cells above the base plane z = 0, the widest horizontal extent
        (m), the share of reachable cells near each singularity kind and the best
        1/cond."""
        r = self.reachable
        if not r.any():
            return {"volume_m3": 0.0}
        zz = np.broadcast_to(self.zs[:, None, None], r.shape)[r]
        xx = np.broadcast_to(self.xs[None, None, :], r.shape)[r]
        return {
            "volume_m3": float(r.sum()) * self.cell_volume,
            "z_min_m": float(zz.min()), "z_max_m": float(zz.max()),
            "step_xy_m": float(self.xs[1] - self.xs[0]), "step_z_m": float(self.zs[1] - self.zs[0]),
            "above_base_share": float(np.mean(zz > 0.0)),
            "x_extent_m": float(xx.max() - xx.min()),
            "near_serial_share": float(np.mean(self.serial[r] < NEAR_SINGULAR)),
            "near_parallel_share": float(np.mean(self.parallel[r] < NEAR_SINGULAR)),
            "best_inv_cond": float(np.nanmax(self.inv_cond[r])),
        }


def refined(grid: WorkspaceGrid) -> WorkspaceGrid:
    """The grid with every step halved (2n - 1 points: it holds the points of ``grid``)."""
    return WorkspaceGrid(2 * grid.n_xy - 1, 2 * grid.n_z - 1)


def bounding_box(params: RobotParams) -> tuple[float, float, float]:
    """(half width in x and y, lowest z, highest z) that contains every plate position."""
    reach = params.l_a + params.l_b
    half = abs(params.r_a - params.r_b) + reach
    return half, -reach, reach


def workspace_map(model: ModuleType, params: RobotParams,
                  grid: WorkspaceGrid = WorkspaceGrid()) -> WorkspaceMap:
    """Sample the box of ``bounding_box`` and evaluate IK and the singularity measures."""
    half, z_lo, z_hi = bounding_box(params)
    xs = np.linspace(-half, half, grid.n_xy)
    zs = np.linspace(z_lo, z_hi, grid.n_z)
    zz, yy, xx = np.meshgrid(zs, xs, xs, indexing="ij")
    reachable, mu = _evaluate(model, params, np.stack([xx, yy, zz], axis=-1))
    return WorkspaceMap(xs, xs.copy(), zs, reachable, mu[..., 0], mu[..., 1], mu[..., 2])


def _evaluate(model: ModuleType, params: RobotParams, x: np.ndarray):
    """Reachability and the three measures (NaN where unreachable) at plate positions x.

    Reachable: ik succeeds (elbows out) and fk of that q gives x back, i.e. x is
    the assembly with the plate below the elbows (the working mode of both).
    """
    p = params.as_tuple()
    q, status = model.ik_with_status(p, x)
    mu, mu_status = model.singularity_measures_with_status(p, q, x)
    with np.errstate(invalid="ignore"):
        back = np.linalg.norm(model.fk(p, q) - x, axis=-1) < 1e-9 * params.l_b
    reachable = (status == model.OK) & (mu_status == model.OK) & back
    return reachable, np.where(reachable[..., None], mu, np.nan)


def horizontal_slice(model: ModuleType, params: RobotParams, z: float, n: int = 121
                     ) -> WorkspaceMap:
    """One horizontal cut at height z (m), finer than the 3-D map."""
    half, _, _ = bounding_box(params)
    xs = np.linspace(-half, half, n)
    yy, xx = np.meshgrid(xs, xs, indexing="ij")
    reachable, mu = _evaluate(model, params, np.stack([xx, yy, np.full_like(xx, z)], -1)[None])
    zs = np.array([z, z + 1.0])
    return WorkspaceMap(xs, xs.copy(), zs, reachable, mu[..., 0], mu[..., 1], mu[..., 2])


def best_height(wmap: WorkspaceMap) -> float:
    """The grid height with the most reachable cells (m): a good default cut."""
    return float(wmap.zs[int(np.argmax(wmap.reachable.sum(axis=(1, 2))))])
