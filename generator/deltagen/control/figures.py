"""PNG figures of the documentation (``deltagen figure ...``), drawn with matplotlib's
object API on the Agg canvas (no pyplot global state, no display)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .experiments import MassMatrixCut, TrackingResult
from .task_space import TaskResult


def _save(fig: Figure, out: Path) -> Path:
    out.parent.mkdir(parents=True, exist_ok=True)
    FigureCanvasAgg(fig)
    fig.savefig(out, dpi=110)
    return out


def mass_matrix_plot(cut: MassMatrixCut, title: str) -> Figure:
    """Codourey's Fig. 4: the nine entries of M (kg m^2) over the cut, one panel each,
    each with its own colour bar (on one shared scale the couplings, a third of the
    diagonal, wash out)."""
    fig = Figure(figsize=(11, 9), layout="constrained")
    ext = 1e3 * np.array([cut.xs[0], cut.xs[-1], cut.ys[0], cut.ys[-1]])
    axes = fig.subplots(3, 3, sharex=True, sharey=True)
    for i in range(3):
        for j in range(3):
            ax = axes[i, j]
            entry = cut.m[..., i, j]
            im = ax.imshow(entry, origin="lower", extent=ext, vmin=np.nanmin(entry),
                           vmax=np.nanmax(entry), cmap="viridis" if i == j else "cividis")
            fig.colorbar(im, ax=ax, shrink=0.9, label="kg m²" if j == 2 else None)
            ax.set_title(f"M[{i + 1}{j + 1}]")
            if i == 2:
                ax.set_xlabel("x (mm)")
            if j == 0:
                ax.set_ylabel("y (mm)")
    fig.suptitle(f"{title}: M over z = {1e3 * cut.z:.0f} mm, each entry on its own scale\n"
                 f"max/min diagonal {cut.diag_ratio:.2f}, max |M_ij|/M_ii "
                 f"{cut.coupling_ratio:.2f} (mean {cut.coupling_mean_ratio:.2f})")
    return fig


def mass_matrix_figure(cut: MassMatrixCut, title: str, out: Path) -> Path:
    """``mass_matrix_plot`` written to ``out`` (PNG)."""
    return _save(mass_matrix_plot(cut, title), out)


def tracking_figure(res: TrackingResult, title: str, out: Path) -> Path:
    """Codourey's Fig. 6: joint and plate tracking errors of each controller."""
    fig = Figure(figsize=(10, 7), layout="constrained")
    ax_q, ax_x, ax_z = fig.subplots(3, 1, sharex=True)
    eq = 1e3 * np.linalg.norm(res.q - res.q_ref[None], axis=-1)
    ex = 1e3 * np.linalg.norm(res.x - res.x_ref[None], axis=-1)
    for b, row in enumerate(res.table):
        ax_q.plot(res.t, eq[b], lw=1, label=row["controller"])
        ax_x.plot(res.t, ex[b], lw=1)
    for ax, e in ((ax_q, eq), (ax_x, ex)):
        ax.set_yscale("log")
        ax.set_ylim(1e-3 * np.max(e), 2 * np.max(e))
    ax_q.set_ylabel("|q_d - q| (mrad)")
    ax_x.set_ylabel("|X_d - X| (mm)")
    ax_q.legend(ncol=4, fontsize=8)
    for k, name in ((0, "x_d"), (1, "y_d"), (2, "z_d")):
        ax_z.plot(res.t, 1e3 * (res.x_ref[:, k] - res.x_ref[0, k]), label=f"{name} - {name}(0)")
    ax_z.set_ylabel("reference (mm)")
    ax_z.set_xlabel("t (s)")
    ax_z.legend(fontsize=8)
    fig.suptitle(title)
    return _save(fig, out)


def robustness_plot(res: TaskResult, rows: list[dict], title: str) -> Figure:
    """Thesis chapter 3: predicted against simulated steady-state error of the stable
    P cases, Cartesian laws (mm) and sensor-space laws (px) in panels of their own,
    and |e(t)| of the Cartesian P and PI cases (diverged runs end where they left
    the 0.3 m band around the target)."""
    fig = Figure(figsize=(16, 5), layout="constrained")
    ax_mm, ax_px, ax_p, ax_pi = fig.subplots(1, 4)
    for ax, unit, marker, where in ((ax_mm, "mm", "o", "Cartesian"),
                                    (ax_px, "px", "s", "sensor-space")):
        sel = [r for r in rows if r["unit"] == unit and r["law"].startswith("p-")
               and np.all(np.isfinite(r["predicted"])) and not r["diverged"]]
        if sel:
            pred = np.concatenate([r["predicted"] for r in sel])
            simd = np.concatenate([r["simulated"] for r in sel])
            ax.plot(pred, simd, marker, ls="none", label="x/y/z components")
            lim = [min(pred.min(), simd.min()), max(pred.max(), simd.max())]
            ax.plot(lim, lim, "k-", lw=0.6, label="simulated = predicted")
            ax.legend(fontsize=8)
        ax.set_title(f"{where} P laws: steady-state error", fontsize=10)
        ax.set_xlabel(f"predicted (K'K_pD_c)^-1 (I - K'D_c) alpha ({unit})")
        ax.set_ylabel(f"simulated, mean of the last 10 % ({unit})")
    for ax, law in ((ax_p, "p-cart"), (ax_pi, "pi-cart")):
        for b, case in enumerate(res.cases):
            if case.law == law:
                ax.plot(res.t, 1e3 * np.linalg.norm(res.e[b], axis=-1), lw=1, label=case.label)
        ax.set_yscale("log")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("|e_x| (mm)")
        ax.set_title(law, fontsize=10)
    ax_pi.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))  # off the curves
    fig.suptitle(title)
    return fig


def robustness_figure(res: TaskResult, rows: list[dict], title: str, out: Path) -> Path:
    """``robustness_plot`` written to ``out`` (PNG)."""
    return _save(robustness_plot(res, rows, title), out)
