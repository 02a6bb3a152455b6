"""``deltagen report``: one Markdown page per robot that lets a reader check the model.

The page holds the parameters and the lumped quantities, the derived equations
in LaTeX (printed from the same SymPy expressions the kernels are built from),
the operation counts, a verification table measured on this robot, and the
workspace figures.  No dates: the same robot and generator give the same page.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import sympy as sp

from ..checking import check
from ..derivation import constraints, dynamics, geometry
from . import figures
from ..specs import kernels
from ..lowering import sx as lowering, opcount
from . import workspace
from ..description.params import PARAM_NAMES, PARAM_UNITS, RobotParams
from ..derivation.program import Program
from ..checking.runtime import GENERATED_DIR, generated_model
from ..derivation.symbols import Q, X


#: LaTeX names: joints numbered from 1 like the arms in the text, plate position x, y, z.
_NAMES = {**{Q[i]: f"q_{i + 1}" for i in range(3)}, X[0]: "x", X[1]: "y", X[2]: "z"}


def _eq(lhs: str, rhs: sp.Expr) -> str:
    return f"$$ {lhs} = {sp.latex(rhs, symbol_names=_NAMES)} $$"


def equations() -> list[str]:
    """The derivation, step by step, as LaTeX display equations."""
    q1 = Q[0]
    s1 = X - geometry.sphere_centre(0, q1)
    a, b, c = constraints.trig_coefficients(0)
    prog = Program()
    lm = dynamics.lumped_masses(prog)
    lumped = {sym: expr for sym, expr in prog.steps}
    v = dynamics.potential_energy(lm, Q, X).xreplace(lumped)
    return [
        "Closure of arm i (Codourey eq. 5-7, corrected), with the plate centre X:",
        r"$$ \Phi_i(q, X) = s_i^\top s_i - l_b^2 = 0, \qquad s_i = X - P_i(q_i) $$",
        "Arm 1 (the others are rotated by 120 and 240 degrees):",
        _eq(r"s_1", s1), _eq(r"b_1 = \partial s_1 / \partial q_1", sp.diff(s1, q1)),
        r"Inverse kinematics, per arm $A \sin q_i + B \cos q_i + C = 0$, arm 1:",
        _eq("A", a), _eq("B", b), _eq("C", c),
        r"$$ q_i = \operatorname{atan2}(-AC + Bw,\; -BC - Aw), \quad w = \sqrt{A^2 + B^2 - C^2} $$",
        r"Velocities and accelerations, with $S$ the matrix of rows $s_i^\top$ and "
        r"$D = \operatorname{diag}(s_i^\top b_i)$ (Codourey eq. 12-14):",
        r"$$ J = -S^{-1} D, \qquad J^{-1} = -D^{-1} S $$",
        r"$$ \dot J \dot q = -S^{-1} v, \qquad v_i = \dot s_i^\top \dot s_i "
        r"+ s_i^\top \frac{\partial b_i}{\partial q_i} \dot q_i^2, \quad \dot s_i = \dot X + b_i \dot q_i $$",
        "Lumped masses (Codourey eq. 16-18) and potential energy:",
        _eq("m_{nt}", lumped[lm.m_nt]), _eq("m_b r_{Gb}", lumped[lm.mb_rgb]),
        _eq("I_b", lumped[lm.i_b]), _eq("V", v),
        "Dynamics (Codourey eq. 24, 27):",
        r"$$ M = I_b \mathbf{1} + m_{nt} J^\top J, \quad c = m_{nt} J^\top \dot J \dot q, "
        r"\quad g = \frac{\partial V}{\partial q} + J^\top \frac{\partial V}{\partial X}, "
        r"\quad \tau = M \ddot q + c + g $$",
    ]


def _parameter_table(robot: RobotParams) -> list[str]:
    rows = ["| parameter | value | unit |", "|---|---|---|"]
    rows += [f"| `{n}` | {v:.6g} | {PARAM_UNITS[n]} |" for n, v in zip(PARAM_NAMES,
                                                                       robot.as_tuple())]
    return rows


def _operation_table() -> list[str]:
    rows = ["| kernel | total | + − | × | ÷ | √ | trig |", "|---|---|---|---|---|---|---|"]
    for lk in lowering.lower_model(kernels.lumped_model()):
        o = opcount.count_operations(lk.function)
        rows.append(f"| `delta_{lk.spec.name}` | {o['total']} | {o['add']} | {o['mul']} | "
                    f"{o['div']} | {o['sqrt']} | {o['trig']} |")
    return rows


def _verification_table(robot: RobotParams) -> list[str]:
    mod = generated_model("delta_model")
    p = robot.as_tuple()
    rows = ["| check | worst relative error |", "|---|---|"]
    fd = check.fd_self_check(mod, p)
    n = int(fd.pop("states"))
    rows += [f"| {name} ({n} seeded states) | {err:.1e} |" for name, err in fd.items()]
    if check.c_compiler():
        cvn = check.c_vs_numpy(GENERATED_DIR / "c", mod, "delta", p)
        rows.append(f"| C against NumPy, worst over {len(cvn)} kernels | {max(cvn.values()):.1e} |")
    q, x, _ = check.sample_states(mod, p, 200, 1)
    mass = mod.mass_matrix(p, q, x)
    eig = np.linalg.eigvalsh(mass)
    asym = np.abs(mass - np.swapaxes(mass, -1, -2)).max() / np.abs(mass).max()
    rows.append(f"| M symmetric: max asymmetry / max entry | {asym:.1e} |")
    rows.append(f"| M positive definite: smallest eigenvalue (kg m²), 200 states | "
                f"{eig.min():.4g} |")
    return rows


def cycle_plot(robot: RobotParams, name: str, out_dir: Path, stem: str | None = None) -> Path:
    """Torques of both models and the rod model's forearm forces along the benchmark cycle."""
    from .lumping import cycle

    lumped, rod = generated_model("delta_model"), generated_model("delta_rod_model")
    ref, _ = cycle(lumped, robot)
    p = robot.as_tuple()
    return figures.cycle_figure(
        ref.t, lumped.inverse_dynamics(p, ref.q, ref.qd, ref.qdd),
        rod.inverse_dynamics(p, ref.q, ref.qd, ref.qdd),
        rod.forearm_force(p, ref.q, ref.qd, ref.qdd), name,
        out_dir / f"{name if stem is None else stem}_cycle.png")


def _workspace_text(mod, robot: RobotParams, wmap: workspace.WorkspaceMap) -> list[str]:
    """The workspace paragraph: volume and heights on the grid of ``deltagen workspace``,
    their change on a grid twice as fine, and what lies above the base."""
    s = wmap.summary()
    n = len(wmap.xs)
    fine_grid = workspace.refined(workspace.WorkspaceGrid(n, len(wmap.zs)))
    fine = workspace.workspace_map(mod, robot, fine_grid).summary()
    change = abs(fine["volume_m3"] - s["volume_m3"]) / s["volume_m3"]
    further = fine["z_min_m"] < s["z_min_m"] or fine["z_max_m"] > s["z_max_m"]
    return [
        f"Reachable volume {s['volume_m3']:.4g} m³, z from {s['z_min_m']:.4g} to "
        f"{s['z_max_m']:.4g} m: plate positions on a {n} × {n} × {len(wmap.zs)} grid "
        f"(steps {1e3 * s['step_xy_m']:.0f} mm in x and y, {1e3 * s['step_z_m']:.0f} mm in z, "
        "the grid and numbers of `deltagen workspace`), plate below the elbows; "
        f"{100 * s['near_serial_share']:.1f} % of it within {workspace.NEAR_SINGULAR} of a "
        f"type-1 and {100 * s['near_parallel_share']:.1f} % within "
        f"{workspace.NEAR_SINGULAR} of a type-2 singularity.", "",
        f"Resolution: on the grid with half the steps ({fine_grid.n_xy}³) the volume is "
        f"{fine['volume_m3']:.4g} m³ ({100 * change:.1f} % apart) and z runs from "
        f"{fine['z_min_m']:.4g} to {fine['z_max_m']:.4g} m. The volume is good to about that "
        "difference. The heights are those of the lowest and highest grid planes holding a "
        "reachable point, so the true extent reaches at least that far"
        + ("; the finer grid finds reachable points further out at the workspace's thin "
           "rims." if further else "."), "", _above_base(mod, robot, wmap)]


def _above_base(mod, robot: RobotParams, wmap: workspace.WorkspaceMap) -> str:
    """What the reachable points above the base plane z = 0 ask of the arms."""
    zz, yy, xx = np.meshgrid(wmap.zs, wmap.ys, wmap.xs, indexing="ij")
    up = wmap.reachable & (zz > 0.0)
    if not up.any():
        return "No reachable grid point lies above the base plane z = 0."
    q = mod.ik(robot.as_tuple(), np.stack([xx[up], yy[up], zz[up]], -1))
    ordinary = np.all((q >= 0.0) & (q <= np.pi / 2), axis=-1)
    how = ("every one of them with an arm above horizontal (q < 0) or folded back past "
           "vertical (q > 90°)" if not ordinary.any() else
           f"{100 * np.mean(~ordinary):.0f} % of them with an arm above horizontal or past "
           "vertical")
    return (f"{100 * up.sum() / wmap.reachable.sum():.1f} % of the reachable grid points lie "
            f"above the base plane (z > 0), {how}. The model has no joint limits and no "
            "collision bodies (arms, base frame): these points are kinematically valid, "
            "but a built robot's arm range and frame exclude them.")


def write_report(robot: RobotParams, name: str, out_dir: Path, stem: str | None = None
                 ) -> Path:
    """Write ``out_dir/<stem>.md`` and its figures ``out_dir/<stem>_*.png`` (stem
    None: ``name``, the robot's name in the title)."""
    mod = generated_model("delta_model")
    stem = name if stem is None else stem
    cycle_png = cycle_plot(robot, name, out_dir, stem)
    wmap = workspace.workspace_map(mod, robot)
    z = workspace.best_height(wmap)
    cut = workspace.horizontal_slice(mod, robot, z)
    slice_png = figures.workspace_slice_figure(cut, name, out_dir / f"{stem}_workspace_slice.png")
    view_png = figures.workspace_3d_figure(wmap, name, out_dir / f"{stem}_workspace_3d.png")
    lines = [f"# Model report: {name}", "",
             "Written by `deltagen report` from the generator's own SymPy derivation and the "
             "emitted kernels in generated/.", "", "## Parameters", "",
             *_parameter_table(robot), "", "## Derivation", "", *equations(), "",
             "## Operation counts of the emitted C", "", *_operation_table(), "",
             "## Verification on this robot", "", *_verification_table(robot), "",
             "## Workspace", "", *_workspace_text(mod, robot, wmap), "",
             f"![workspace slice]({slice_png.name})", "", f"![workspace 3-D]({view_png.name})", "",
             "## Torques and forearm forces along a fast cycle", "",
             "The 25/305/25 mm pick-and-place cycle, there and back, placed and timed as the "
             "project's benchmarks (`control.experiments.benchmark_cycle`): motor torques of "
             "the lumped and the rod model, and the rod model's forearm forces (tension "
             "positive: a negative force pushes the ball joints together).", "",
             f"![cycle]({cycle_png.name})", ""]
    path = out_dir / f"{stem}.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path


