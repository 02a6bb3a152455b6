"""The reachable workspace of a robot of any family, sampled on a grid, with its conditioning.

Every grid point is a plate position X; it is reachable when the family's
emitted ``ik`` succeeds and its ``fk`` gives X back.  There
``singularity_measures`` gives the distance to the serial (type 1)
singularity, which bounds the workspace, to the parallel (type 2) one, and
1/cond_F(J).  All lengths in m.  Per family:

- rotary (``delta_model``): as above;
- linear (``delta_linear_model``): the carriage heights q_i must also lie in the
  rails' travel ``RailTravel`` (the robot file does not hold it): the cut at
  height z is then the intersection of the three annuli of rail i about its
  rail, d_i <= l_b and sqrt(l_b^2 - (q_max - z)^2) <= d_i <= sqrt(l_b^2 - (q_min - z)^2)
  (q_i = z + sqrt(l_b^2 - d_i^2), carriage above the plate);
- four-axis (``delta4_model``): the workspace of X with psi = 0; psi = q4 is free
  at every X (the fourth axis is decoupled), so psi plays no part.  ``ik``
  refuses X beyond the shaft's reach (|X - B_s| > l_shaft_upper + l_shaft_lower).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import numpy as np

from ..checking.runtime import family_of

#: The emitted NumPy module of each family whose workspace ``workspace_map`` samples.
FAMILY_MODELS = {"rotary": "delta_model", "linear": "delta_linear_model",
                 "four_axis": "delta4_model"}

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
    """Grid axes (m), reachability and measures on the (n_z, n_xy, n_xy) grid (NaN outside);
    ``edge_is_serial``: the workspace ends at the type-1 singularity (False where the
    rails' travel ends it, as on a linear Delta)."""

    xs: np.ndarray
    ys: np.ndarray
    zs: np.ndarray
    reachable: np.ndarray
    serial: np.ndarray
    parallel: np.ndarray
    inv_cond: np.ndarray
    edge_is_serial: bool = True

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


@dataclass(frozen=True)
class RailTravel:
    """The travel of a linear Delta's carriages: q_min <= q_i <= q_max (m) on every rail."""

    q_min: float
    q_max: float

    def __post_init__(self) -> None:
        for name in ("q_min", "q_max"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) \
                    or not np.isfinite(value):
                raise ValueError(f"RailTravel.{name} = {value!r}: must be a finite number (m)")
        if not self.q_min < self.q_max:
            raise ValueError(f"RailTravel: q_min = {self.q_min!r} m, q_max = {self.q_max!r} m: "
                             "must have q_min < q_max")


def family_of_params(params) -> str:
    """"rotary", "linear" or "four_axis": the ``family`` of the parameter set."""
    return getattr(params, "family", "rotary")


def check_family(model: ModuleType, params, rails: RailTravel | None) -> str:
    """The family of ``params``, after checking that ``model`` is that family's and that
    ``rails`` is given exactly for a linear Delta; a ValueError names what is wrong."""
    family = family_of_params(params)
    if family_of(model) != family:
        raise ValueError(f"workspace: model {model.__name__} is a {family_of(model)} Delta's, "
                         f"the parameters a {family} Delta's ({FAMILY_MODELS[family]})")
    if family == "linear" and rails is None:
        raise ValueError("workspace of a linear Delta: the rails' travel (q_min, q_max) is "
                         "needed and no robot file holds it (give RailTravel, or --rails)")
    if family != "linear" and rails is not None:
        raise ValueError(f"workspace: rails = {rails!r}: a rail travel is for linear Deltas "
                         f"only, this is a {family} Delta")
    return family


def refined(grid: WorkspaceGrid) -> WorkspaceGrid:
    """The grid with every step halved (2n - 1 points: it holds the points of ``grid``)."""
    return WorkspaceGrid(2 * grid.n_xy - 1, 2 * grid.n_z - 1)


def bounding_box(params, rails: RailTravel | None = None) -> tuple[float, float, float]:
    """(half width in x and y, lowest z, highest z) that contains every plate position:
    |r_a - r_b| + l_a + l_b and z within +-(l_a + l_b) (rotary, four-axis); |r_a - r_b| +
    l_b and z in [q_min - l_b, q_max] (linear, carriages above the plate)."""
    if family_of_params(params) == "linear":
        if rails is None:
            raise ValueError("bounding_box of a linear Delta: the rails' travel is needed")
        return abs(params.r_a - params.r_b) + params.l_b, rails.q_min - params.l_b, rails.q_max
    reach = params.l_a + params.l_b
    half = abs(params.r_a - params.r_b) + reach
    return half, -reach, reach


def workspace_map(model: ModuleType, params, grid: WorkspaceGrid = WorkspaceGrid(),
                  rails: RailTravel | None = None) -> WorkspaceMap:
    """Sample the box of ``bounding_box`` and evaluate IK and the singularity measures
    (``model`` is the family's emitted module, FAMILY_MODELS; ``rails`` for linear only)."""
    check_family(model, params, rails)
    half, z_lo, z_hi = bounding_box(params, rails)
    xs = np.linspace(-half, half, grid.n_xy)
    zs = np.linspace(z_lo, z_hi, grid.n_z)
    zz, yy, xx = np.meshgrid(zs, xs, xs, indexing="ij")
    reachable, mu = _evaluate(model, params, np.stack([xx, yy, zz], axis=-1), rails)
    return WorkspaceMap(xs, xs.copy(), zs, reachable, mu[..., 0], mu[..., 1], mu[..., 2],
                        rails is None)


def _evaluate(model: ModuleType, params, x: np.ndarray, rails: RailTravel | None = None):
    """Reachability and the three measures (NaN where unreachable) at plate positions x
    (..., 3).

    Reachable: ik succeeds (elbows out; carriages above the plate) and fk of that q
    gives x back, i.e. x is the assembly with the plate below the elbows (the
    working mode of both); for a linear Delta also every q_i within ``rails``; for a
    four-axis Delta x is (X, psi = 0) and the fourth measure (L / l_b) is left out.
    """
    p = params.as_tuple()
    four = family_of_params(params) == "four_axis"
    if four:
        x = np.concatenate([x, np.zeros(x.shape[:-1] + (1,))], axis=-1)
    q, status = model.ik_with_status(p, x)
    mu, mu_status = model.singularity_measures_with_status(p, q, x)
    with np.errstate(invalid="ignore"):
        back = np.linalg.norm(model.fk(p, q) - x, axis=-1) < 1e-9 * params.l_b
        if rails is not None:
            back &= np.all((q >= rails.q_min) & (q <= rails.q_max), axis=-1)
    reachable = (status == model.OK) & (mu_status == model.OK) & back
    return reachable, np.where(reachable[..., None], mu[..., :3], np.nan)


def horizontal_slice(model: ModuleType, params, z: float, n: int = 121,
                     rails: RailTravel | None = None) -> WorkspaceMap:
    """One horizontal cut at height z (m), finer than the 3-D map."""
    check_family(model, params, rails)
    half, _, _ = bounding_box(params, rails)
    xs = np.linspace(-half, half, n)
    yy, xx = np.meshgrid(xs, xs, indexing="ij")
    cut = np.stack([xx, yy, np.full_like(xx, z)], -1)[None]
    reachable, mu = _evaluate(model, params, cut, rails)
    zs = np.array([z, z + 1.0])
    return WorkspaceMap(xs, xs.copy(), zs, reachable, mu[..., 0], mu[..., 1], mu[..., 2],
                        rails is None)


def best_height(wmap: WorkspaceMap) -> float:
    """The grid height with the most reachable cells (m): a good default cut."""
    return float(wmap.zs[int(np.argmax(wmap.reachable.sum(axis=(1, 2))))])
