"""PNG figures of the README (``deltagen figure ...``), drawn with matplotlib's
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


def mass_matrix_figure(cut: MassMatrixCut, title: str, out: Path) -> Path:
    """Codourey's Fig. 4: the nine entries of M (kg m^2) over the cut, one panel each."""
    fig = Figure(figsize=(10, 9), layout="constrained")
    ext = 1e3 * np.array([cut.xs[0], cut.xs[-1], cut.ys[0], cut.ys[-1]])
    diag = np.diagonal(cut.m, axis1=-2, axis2=-1)
    lo, hi = np.nanmin(cut.m), np.nanmax(diag)
    axes = fig.subplots(3, 3, sharex=True, sharey=True)
    for i in range(3):
        for j in range(3):
            ax = axes[i, j]
            im = ax.imshow(cut.m[..., i, j], origin="lower", extent=ext, vmin=lo, vmax=hi,
                           cmap="viridis")
            ax.set_title(f"M[{i + 1}{j + 1}]")
            if i == 2:
                ax.set_xlabel("x (mm)")
            if j == 0:
                ax.set_ylabel("y (mm)")
    fig.colorbar(im, ax=axes, shrink=0.8, label="kg m²")
    fig.suptitle(f"{title}: M over z = {1e3 * cut.z:.0f} mm; max/min diagonal "
                 f"{cut.diag_ratio:.2f}, max |M_ij|/M_ii {cut.coupling_ratio:.2f} "
                 f"(mean {cut.coupling_mean_ratio:.2f})")
    return _save(fig, out)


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


def robustness_figure(res: TaskResult, rows: list[dict], title: str, out: Path) -> Path:
    """Thesis chapter 3: predicted against simulated steady-state error for the
    stable P cases, and |e(t)| of the Cartesian P and PI cases (diverged runs
    end where they left the 0.3 m band around the target)."""
    fig = Figure(figsize=(14, 5), layout="constrained")
    ax_pred, ax_p, ax_pi = fig.subplots(1, 3)
    for unit, marker in (("mm", "o"), ("px", "s")):
        sel = [r for r in rows if r["unit"] == unit and r["law"].startswith("p-")
               and np.all(np.isfinite(r["predicted"])) and not r["diverged"]]
        if sel:
            pred = np.concatenate([r["predicted"] for r in sel])
            simd = np.concatenate([r["simulated"] for r in sel])
            ax_pred.plot(pred, simd, marker, ls="none", label=f"P, x/y/z components ({unit})")
    lim = ax_pred.get_xlim()
    ax_pred.plot(lim, lim, "k-", lw=0.6)
    ax_pred.set_xlabel("predicted (K'K_pD_c)^-1 (I - K'D_c) alpha")
    ax_pred.set_ylabel("simulated, mean of the last 10 %")
    ax_pred.legend(fontsize=8)
    for ax, law in ((ax_p, "p-cart"), (ax_pi, "pi-cart")):
        for b, case in enumerate(res.cases):
            if case.law == law:
                ax.plot(res.t, 1e3 * np.linalg.norm(res.e[b], axis=-1), lw=1, label=case.label)
        ax.set_yscale("log")
        ax.set_xlabel("t (s)")
        ax.set_ylabel("|e_x| (mm)")
        ax.set_title(law, fontsize=10)
    ax_pi.legend(fontsize=7)
    fig.suptitle(title)
    return _save(fig, out)
