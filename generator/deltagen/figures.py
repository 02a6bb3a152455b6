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


def cycle_figure(t: np.ndarray, tau_lumped: np.ndarray, tau_rod: np.ndarray,
                 forces: np.ndarray, title: str, out: Path) -> Path:
    """Motor torques (lumped and rod model) and forearm forces along one cycle.

    t (N,) s; tau_* (N, 3) N m; forces (N, 3) N, tension positive.
    """
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 6.0), sharex=True)
    colours = ("tab:blue", "tab:orange", "tab:green")
    for i, colour in enumerate(colours):
        top.plot(t, tau_rod[:, i], color=colour, label=f"motor {i + 1}, rod model")
        top.plot(t, tau_lumped[:, i], color=colour, linestyle="--",
                 label=f"motor {i + 1}, lumped model")
        bottom.plot(t, forces[:, i], color=colour, label=f"forearm {i + 1}")
    top.set_ylabel("torque (N m)")
    top.legend(fontsize=7, ncol=2)
    top.set_title(f"{title}: fast pick-and-place cycle")
    bottom.axhline(0.0, color="0.5", linewidth=0.8)
    bottom.set_ylabel("forearm force (N)\ntension > 0")
    bottom.set_xlabel("time (s)")
    bottom.legend(fontsize=7)
    if np.allclose(tau_rod[:, 1], tau_rod[:, 2], rtol=1e-6, atol=1e-9 * np.abs(tau_rod).max()):
        top.text(0.01, 0.02, "motors 2 and 3 coincide: the cycle runs on their mirror line",
                 transform=top.transAxes, fontsize=7)
    fig.tight_layout()
    return save(fig, out)
