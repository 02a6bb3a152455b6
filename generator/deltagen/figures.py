"""Workspace figures (matplotlib, Agg, PNG): a horizontal slice and a 3-D view.

Colour: 1/cond_F(J) (0 at a singularity, at most 1/3).  Cells within
NEAR_SINGULAR of a serial (type 1) singularity are outlined in one colour,
of a parallel (type 2) one in another, so the figure reads without the text.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .workspace import NEAR_SINGULAR, WorkspaceMap  # noqa: E402

_METADATA = {"Software": None, "Creation Time": None}


def save(fig, out: Path) -> Path:
    """Write a PNG without a timestamp (same data, same bytes)."""
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110, metadata=_METADATA)
    plt.close(fig)
    return out


def workspace_slice_figure(cut: WorkspaceMap, title: str, out: Path) -> Path:
    """The cut at one height: conditioning, and both singularity kinds outlined."""
    fig, ax = plt.subplots(figsize=(6.4, 5.4))
    mm = 1000.0
    extent = [cut.xs[0] * mm, cut.xs[-1] * mm, cut.ys[0] * mm, cut.ys[-1] * mm]
    img = ax.imshow(cut.inv_cond[0], origin="lower", extent=extent, cmap="viridis",
                    vmin=0.0, vmax=1.0 / 3.0)
    fig.colorbar(img, ax=ax, label="1 / cond_F(J)  (0 = singular)")
    xx, yy = np.meshgrid(cut.xs * mm, cut.ys * mm)
    # Outside the workspace lies beyond the serial singularity (its measure is 0
    # on the boundary), but not beyond a parallel one.
    for field, outside, colour, label in (
            (cut.serial, 0.0, "tab:red", "near type-1 (serial)"),
            (cut.parallel, 1.0, "white", "near type-2 (parallel)")):
        data = np.nan_to_num(field[0], nan=outside)
        if data.min() < NEAR_SINGULAR:
            ax.contour(xx, yy, data, levels=[NEAR_SINGULAR], colors=[colour], linewidths=1.5)
        ax.plot([], [], color=colour, label=f"{label}: measure = {NEAR_SINGULAR}")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(f"{title}\nreachable cut at z = {cut.zs[0] * mm:.0f} mm")
    ax.legend(loc="lower right", fontsize=8, facecolor="0.8")
    return save(fig, out)


def workspace_3d_figure(wmap: WorkspaceMap, title: str, out: Path, max_points: int = 6000
                        ) -> Path:
    """Reachable grid points coloured by conditioning; near-singular points marked."""
    r = wmap.reachable
    zz, yy, xx = np.meshgrid(wmap.zs, wmap.ys, wmap.xs, indexing="ij")
    pts = np.stack([xx[r], yy[r], zz[r]], -1) * 1000.0
    colour = wmap.inv_cond[r]
    near1 = wmap.serial[r] < NEAR_SINGULAR
    near2 = wmap.parallel[r] < NEAR_SINGULAR
    step = max(1, len(pts) // max_points)
    fig = plt.figure(figsize=(7.0, 6.0))
    ax = fig.add_subplot(projection="3d")
    sc = ax.scatter(*pts[::step].T, c=colour[::step], cmap="viridis", vmin=0.0, vmax=1 / 3,
                    s=4, alpha=0.5)
    ax.scatter(*pts[near1].T, color="tab:red", s=8, label="near type-1 (serial)")
    ax.scatter(*pts[near2].T, color="black", s=8, label="near type-2 (parallel)")
    fig.colorbar(sc, ax=ax, shrink=0.7, label="1 / cond_F(J)")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.set_title(f"{title}: reachable workspace")
    ax.legend(loc="upper left", fontsize=8)
    return save(fig, out)
