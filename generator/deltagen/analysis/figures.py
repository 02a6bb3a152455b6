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


#: Outline colours and line styles: the type-2 outline runs both over the
#: colour map and over the white outside, so it is neither white nor a viridis colour.
OUTLINES = {"serial": ("tab:red", "-"), "parallel": ("magenta", "--")}


def workspace_slice_figure(cut: WorkspaceMap, title: str, out: Path) -> Path:
    """``workspace_slice_plot`` written to ``out`` (PNG)."""
    return save(workspace_slice_plot(cut, title), out)


def workspace_slice_plot(cut: WorkspaceMap, title: str):
    """The cut at one height: conditioning, and both singularity kinds outlined."""
    fig, ax = plt.subplots(figsize=(6.4, 5.4))
    mm = 1000.0
    extent = [cut.xs[0] * mm, cut.xs[-1] * mm, cut.ys[0] * mm, cut.ys[-1] * mm]
    img = ax.imshow(cut.inv_cond[0], origin="lower", extent=extent, cmap="viridis",
                    vmin=0.0, vmax=1.0 / 3.0)
    fig.colorbar(img, ax=ax, label="1 / cond_F(J)  (0 = singular)")
    xx, yy = np.meshgrid(cut.xs * mm, cut.ys * mm)
    # Outside the workspace lies beyond the serial singularity (its measure is 0
    # on the boundary; not where the rails' travel ends it), but not beyond a parallel one.
    for field, outside, kind, label in (
            (cut.serial, 0.0 if cut.edge_is_serial else 1.0, "serial", "near type-1 (serial)"),
            (cut.parallel, 1.0, "parallel", "near type-2 (parallel)")):
        colour, style = OUTLINES[kind]
        data = np.nan_to_num(field[0], nan=outside)
        if data.min() < NEAR_SINGULAR:
            ax.contour(xx, yy, data, levels=[NEAR_SINGULAR], colors=[colour], linewidths=1.5,
                       linestyles=[style])
        ax.plot([], [], color=colour, linestyle=style,
                label=f"{label}: measure = {NEAR_SINGULAR}")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(f"{title}\nreachable cut at z = {cut.zs[0] * mm:.0f} mm")
    ax.legend(loc="lower right", fontsize=8)
    return fig


def workspace_3d_figure(wmap: WorkspaceMap, title: str, out: Path, max_points: int = 6000
                        ) -> Path:
    """``workspace_3d_plot`` written to ``out`` (PNG)."""
    return save(workspace_3d_plot(wmap, title, max_points), out)


def workspace_3d_plot(wmap: WorkspaceMap, title: str, max_points: int = 6000):
    """Reachable grid points coloured by conditioning; near-singular points marked."""
    r = wmap.reachable
    zz, yy, xx = np.meshgrid(wmap.zs, wmap.ys, wmap.xs, indexing="ij")
    pts = np.stack([xx[r], yy[r], zz[r]], -1) * 1000.0
    colour = wmap.inv_cond[r]
    near1 = wmap.serial[r] < NEAR_SINGULAR
    near2 = wmap.parallel[r] < NEAR_SINGULAR
    step = max(1, len(pts) // max_points)
    fig = plt.figure(figsize=(7.6, 6.0))
    ax = fig.add_axes((0.0, 0.04, 0.78, 0.88), projection="3d")
    sc = ax.scatter(*pts[::step].T, c=colour[::step], cmap="viridis", vmin=0.0, vmax=1 / 3,
                    s=4, alpha=0.5)
    ax.scatter(*pts[near1].T, color="tab:red", s=8, label="near type-1 (serial)")
    ax.scatter(*pts[near2].T, color="black", s=8, label="near type-2 (parallel)")
    # the colour bar in axes of its own, clear of the z tick labels and the z label
    fig.colorbar(sc, cax=fig.add_axes((0.82, 0.2, 0.025, 0.6)), label="1 / cond_F(J)")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.set_box_aspect(None, zoom=0.88)
    ax.set_title(f"{title}: reachable workspace")
    ax.legend(loc="upper left", fontsize=8)
    return fig


def cycle_figure(t: np.ndarray, tau_lumped: np.ndarray, tau_rod: np.ndarray,
                 forces: np.ndarray, title: str, out: Path) -> Path:
    """``cycle_plot`` written to ``out`` (PNG)."""
    return save(cycle_plot(t, tau_lumped, tau_rod, forces, title), out)


def cycle_plot(t: np.ndarray, tau_lumped: np.ndarray, tau_rod: np.ndarray,
               forces: np.ndarray, title: str):
    """Motor torques (lumped and rod model) and forearm forces along one cycle.

    t (N,) s; tau_* (N, 3) N m; forces (N, 3) N, tension positive.  The legends
    stand to the right of the axes, off the curves.
    """
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8.6, 6.0), sharex=True,
                                      layout="constrained")
    colours = ("tab:blue", "tab:orange", "tab:green")
    for i, colour in enumerate(colours):
        top.plot(t, tau_rod[:, i], color=colour, label=f"motor {i + 1}, rod model")
        top.plot(t, tau_lumped[:, i], color=colour, linestyle="--",
                 label=f"motor {i + 1}, lumped model")
        bottom.plot(t, forces[:, i], color=colour, label=f"forearm {i + 1}")
    top.set_ylabel("torque (N m)")
    note = None
    if np.allclose(tau_rod[:, 1], tau_rod[:, 2], rtol=1e-6, atol=1e-9 * np.abs(tau_rod).max()):
        note = "motors 2 and 3 coincide:\nthe cycle runs on\ntheir mirror line"
    top.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), title=note,
               title_fontsize=7)
    top.set_title(f"{title}: fast pick-and-place cycle")
    bottom.axhline(0.0, color="0.5", linewidth=0.8)
    bottom.set_ylabel("forearm force (N)\ntension > 0")
    bottom.set_xlabel("time (s)")
    bottom.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig
