"""PNG figure of a cycle result: tau(t) against +-tau_max and qd(t) against
+-qd_max per joint for both trajectories, and both path shapes in the vertical
plane of the move (matplotlib object API, Agg canvas, no display)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

STYLES = (("fixed path", "C0", "-"), ("free path", "C3", "--"))


def _limits_panel(ax, trajs, key: str, limit: float, j: int, unit: str) -> None:
    for tr, (label, colour, ls) in zip(trajs, STYLES):
        if tr is not None:
            ax.plot(tr.t, getattr(tr, key)[:, j], color=colour, ls=ls, lw=1.2, label=label)
    for sign in (1, -1):
        ax.axhline(sign * limit, color="k", lw=0.8, ls=":")
    ax.set_ylabel(f"{key}_{j + 1} ({unit})")


def cycle_figure(res, title: str, out: Path) -> Path:
    """Rows: tau_j(t) and qd_j(t) with their limits (dotted), then the paths' shapes
    (progress along pick -> place against height above that line, mm).  ``out``'s
    folder must exist (checked by the command)."""
    lim = res.setup.limits
    trajs = (res.fixed, res.free)
    fig = Figure(figsize=(12, 10), layout="constrained")
    grid = fig.add_gridspec(3, 3)
    for j in range(3):
        _limits_panel(fig.add_subplot(grid[0, j]), trajs, "tau", lim.tau_max[j], j, "N m")
        ax = fig.add_subplot(grid[1, j])
        _limits_panel(ax, trajs, "qd", lim.qd_max[j], j, "rad/s")
        ax.set_xlabel("t (s)")
    fig.axes[0].legend(loc="best", fontsize=8)
    ax = fig.add_subplot(grid[2, :])
    w, n, length = res.clearance.frame()
    for tr, (label, colour, ls) in zip(trajs, STYLES):
        if tr is not None:
            rel = tr.x - res.clearance.pick
            ax.plot(1e3 * rel @ w, 1e3 * rel @ n, color=colour, ls=ls, label=label)
    c = res.clearance
    ax.fill_between(1e3 * np.array([c.corner, length - c.corner]), 0, 1e3 * c.height,
                    color="0.85", label="clearance (no entry)")
    ax.set_xlabel("along pick -> place (mm)")
    ax.set_ylabel("above the line (mm)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(loc="best", fontsize=8)
    times = f"fixed {res.fixed.time:.4f} s" + (f", free {res.free.time:.4f} s" if res.free else "")
    fig.suptitle(f"{title}: payload {res.setup.robot.m_payload:g} kg, one cycle ({times})")
    FigureCanvasAgg(fig)
    fig.savefig(out, dpi=100)
    return out
