"""``deltagen report`` for a linear or four-axis Delta: one Markdown page per robot.

The same kinds of sections as the rotary page (analysis/report.py) where they
apply: the family's parameters, its derivation printed from the SymPy
expressions its kernels are built from, the operation counts of its lowered
kernels, and the verification of ``deltagen check`` measured on this robot
(Jacobians against differences of fk, the C against the NumPy kernels, M
symmetric and positive definite), and the workspace of ``deltagen workspace``
(analysis/workspace.py: for a four-axis Delta that of the plate position X, psi
free; for a linear Delta within the carriages' travel on the rails, which the
robot file does not hold: without it the page says so and has no workspace
figures).  No dates: the same robot and generator give the same page.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import sympy as sp

from ..checking import check
from ..checking.runtime import GENERATED_DIR, generated_model
from ..derivation import geometry, linear_chain, shaft
from ..derivation.program import Program
from ..derivation.symbols import Q, X
from ..lowering import opcount
from ..lowering import sx as lowering
from . import figures, report, workspace

#: family -> (emitted module, page title, joint-space units of q and tau)
FAMILIES = {
    "linear": ("delta_linear_model", "linear Delta (three vertical rails)", ("m", "N")),
    "four_axis": ("delta4_model", "four-axis Delta (tool axis and telescopic shaft)",
                  ("rad", "N m")),
}
_NAMES = {**{Q[i]: f"q_{i + 1}" for i in range(3)}, X[0]: "x", X[1]: "y", X[2]: "z",
          shaft.Q4: "q_4", shaft.QD4: r"\dot q_4"}
RAILS_NOTE = ("No workspace figures: a linear Delta's workspace is bounded by the carriages' "
              "travel on the rails, which the robot file does not hold. Give it as "
              "`deltagen report --rails Q_MIN,Q_MAX` (m, the carriage heights q).")
FAMILY_NOTE = {"four_axis": "The workspace of the plate position X; the tool angle psi = q_4 "
                            "is free at every X (the fourth axis is decoupled).",
               "linear": "Carriages above the plate, every carriage height q_i within the "
                         "rails' travel [{q_min:g}, {q_max:g}] m."}


def _eq(lhs: str, rhs: sp.Expr) -> str:
    return f"$$ {lhs} = {sp.latex(rhs, symbol_names=_NAMES)} $$"


def model_spec(family: str):
    """The family's ModelSpec (its kernels, ports and parameter set)."""
    if family == "linear":
        from ..specs.linear_kernels import linear_model
        return linear_model()
    if family == "four_axis":
        from ..specs.delta4 import delta4_model
        return delta4_model()
    raise ValueError(f"family = {family!r}: a family report is for "
                     f"{' or '.join(FAMILIES)} Deltas")


def linear_equations() -> list[str]:
    """Closure, inverse kinematics and lumped dynamics of the linear Delta, arm 1."""
    s1 = geometry.plate_joint(0, X) - linear_chain.carriage(0, Q[0])
    prog = Program()
    lm = linear_chain.lumped_masses(prog)
    lumped = dict(prog.steps)
    xi, yi, _ = geometry.to_arm_frame(0, X)
    d2 = (xi - (linear_chain.P.r_a - linear_chain.P.r_b)) ** 2 + yi ** 2
    return [
        r"Closure of rail i with the plate centre X, carriage i at height $q_i$ on the "
        r"vertical rail through $R_z(\phi_i)[r_a, 0, 0]^\top$:",
        r"$$ \Phi_i(q, X) = s_i^\top s_i - l_b^2 = 0, \qquad s_i = X + R_z(\phi_i)[r_b, 0, 0]^\top"
        r" - C_i(q_i) $$", "Rail 1 (the others are rotated by 120 and 240 degrees):",
        _eq("s_1", s1), _eq(r"\partial s_1 / \partial q_1", sp.diff(s1, Q[0])),
        r"Inverse kinematics, the carriage above the plate, with $d_i$ the horizontal distance "
        r"of the plate joint from the rail (rail 1):", _eq("d_1^2", d2),
        r"$$ q_i = z + \sqrt{l_b^2 - d_i^2} $$",
        r"Velocities and accelerations, with $S$ the matrix of rows $s_i^\top$ and "
        r"$D = \operatorname{diag}(s_i^\top \partial s_i / \partial q_i)$, as for the rotary "
        r"Delta (Codourey eq. 12-14): $J = -S^{-1} D$, $J^{-1} = -D^{-1} S$.",
        "Lumped masses (the carriage carries its share of the forearms, the plate the rest):",
        _eq("m_{nt}", lumped[lm.m_nt]), _eq("m_c", lumped[lm.i_b]),
        "Dynamics (virtual work, as Codourey eq. 24, 27; q in m, tau in N along the rails):",
        r"$$ M = m_c \mathbf{1} + m_{nt} J^\top J, \quad c = m_{nt} J^\top \dot J \dot q, \quad "
        r"g = m_c g_0 (1, 1, 1)^\top + J^\top (0, 0, m_{nt} g_0)^\top, \quad "
        r"\tau = M \ddot q + c + g $$",
    ]


def four_axis_equations() -> list[str]:
    """The rotary Delta's derivation for the three arms, then the shaft and the fourth axis."""
    prog = Program()
    i4 = shaft.fourth_axis_inertia(prog)
    u = shaft.shaft_direction(X)
    return [
        "The three arms and the plate are the rotary Delta's (Codourey's lumped model):",
        *report.equations(), "",
        r"Fourth axis: a motor on the base turns the tool flange through a telescopic shaft "
        r"with a universal joint at each end, both in phase, so the flange angle is "
        r"$\psi = q_4$ and $x = (X, \psi)$. The shaft runs from its base joint $B_s$ to the "
        "plate centre along the unit direction u:",
        _eq("B_s", shaft.base_joint()), _eq("u", u),
        r"Tubes (uniform slender rods; upper one hinged at $B_s$, lower one at X), e.g. the "
        r"upper: $G_u = B_s + u\, l_u / 2$, $T_u = \tfrac12 m_u |\dot G_u|^2 + \tfrac1{24} m_u "
        r"l_u^2 |\dot u|^2$, $V_u = m_u g_0 G_{u,z}$; their energies depend on $(X, \dot X)$ "
        "only and add to the plate's in Lagrange's equations.",
        _eq("T_4", shaft.fourth_axis_kinetic()), _eq("i_4", dict(prog.steps)[i4]),
        r"The fourth coordinate decouples: $M = \operatorname{diag}(M_3, i_4)$, $c_4 = g_4 = 0$, "
        r"$\tau_4 = i_4 \ddot q_4$, with $M_3$, $c_3$, $g_3$ those of the arms with the tubes' "
        "energies.",
    ]


def parameter_table(model, p) -> list[str]:
    ps = model.parameters
    rows = ["| parameter | value | unit |", "|---|---|---|"]
    return rows + [f"| `{n}` | {v:.6g} | {u} |" for n, v, u in zip(ps.names, p, ps.units)]


def operation_table(model) -> list[str]:
    """Operation counts of every lowered kernel of the model (the generation's own)."""
    rows = ["| kernel | total | + − | × | ÷ | √ | trig |", "|---|---|---|---|---|---|---|"]
    for lk in lowering.lower_model(model):
        o = opcount.count_operations(lk.function)
        rows.append(f"| `{model.prefix}_{lk.spec.name}` | {o['total']} | {o['add']} | "
                    f"{o['mul']} | {o['div']} | {o['sqrt']} | {o['trig']} |")
    return rows


def verification_table(family: str, p) -> list[str]:
    """The checks of ``deltagen check`` for the family, measured on this robot."""
    module = FAMILIES[family][0]
    mod = generated_model(module)
    rows = ["| check | worst relative error |", "|---|---|"]
    fd = check.fd_self_check(mod, p)
    n = int(fd.pop("states"))
    rows += [f"| {name} ({n} seeded states) | {err:.1e} |" for name, err in fd.items()]
    if check.c_compiler():
        prefix = model_spec(family).prefix
        cvn = check.c_vs_numpy(GENERATED_DIR / "c", mod, prefix, p)
        rows.append(f"| C against NumPy, worst over {len(cvn)} kernels (limit "
                    f"{check.C_LIMITS['double']:.0e}) | {max(cvn.values()):.1e} |")
    q, x, _ = check.sample_states(mod, p, 200, 1)
    mass = mod.mass_matrix(p, q, x)
    asym = np.abs(mass - np.swapaxes(mass, -1, -2)).max() / np.abs(mass).max()
    rows.append(f"| M symmetric: max asymmetry / max entry | {asym:.1e} |")
    rows.append(f"| M positive definite: smallest eigenvalue, {len(q)} states | "
                f"{np.linalg.eigvalsh(mass).min():.4g} |")
    return rows


def workspace_section(robot, name: str, out_dir: Path, stem: str,
                      rails: workspace.RailTravel | None) -> list[str]:
    """The workspace on the grid of ``deltagen workspace`` and its two figures
    ``<stem>_workspace_slice.png``, ``<stem>_workspace_3d.png`` (a linear Delta without
    ``rails``: the note that they need the rails' travel)."""
    family = workspace.family_of_params(robot)
    if family == "linear" and rails is None:
        return [RAILS_NOTE]
    mod = generated_model(FAMILIES[family][0])
    wmap = workspace.workspace_map(mod, robot, workspace.WorkspaceGrid(), rails)
    if not wmap.reachable.any():
        return ["No reachable plate position on the grid of `deltagen workspace`"
                + (f" within the rails' travel [{rails.q_min:g}, {rails.q_max:g}] m."
                   if rails else ".")]
    cut = workspace.horizontal_slice(mod, robot, workspace.best_height(wmap), rails=rails)
    slice_png = figures.workspace_slice_figure(cut, name, out_dir / f"{stem}_workspace_slice.png")
    view_png = figures.workspace_3d_figure(wmap, name, out_dir / f"{stem}_workspace_3d.png")
    s, n = wmap.summary(), len(wmap.xs)
    note = FAMILY_NOTE[family].format(**(vars(rails) if rails else {}))
    return [f"{note} Reachable volume {s['volume_m3']:.4g} m³, z from {s['z_min_m']:.4g} to "
            f"{s['z_max_m']:.4g} m, on a {n} × {n} × {len(wmap.zs)} grid (steps "
            f"{1e3 * s['step_xy_m']:.0f} mm in x and y, {1e3 * s['step_z_m']:.0f} mm in z: the "
            f"grid and numbers of `deltagen workspace`); {100 * s['near_serial_share']:.1f} % "
            f"of it within {workspace.NEAR_SINGULAR} of a type-1 and "
            f"{100 * s['near_parallel_share']:.1f} % within {workspace.NEAR_SINGULAR} of a "
            "type-2 singularity.", "", f"![workspace slice]({slice_png.name})", "",
            f"![workspace 3-D]({view_png.name})"]


def write_family_report(robot, name: str, out_dir: Path, stem: str | None = None,
                        rails: workspace.RailTravel | None = None) -> Path:
    """Write ``out_dir/<stem>.md`` (stem None: ``name``) and its workspace figures for
    ``robot``, a linear or four-axis parameter set (LinearRobotParams,
    FourAxisRobotParams); ``rails``: a linear Delta's carriage travel."""
    family = workspace.family_of_params(robot)
    model = model_spec(family)
    p = robot.as_tuple()
    problems = model.parameters.problems(p)
    if problems:
        raise ValueError(f"{name}: " + "; ".join(problems))
    stem = name if stem is None else stem
    module, title, (q_unit, tau_unit) = FAMILIES[family]
    eqs = linear_equations() if family == "linear" else four_axis_equations()
    lines = [f"# Model report: {name}", "",
             f"A {title}, kernels `{model.prefix}_*` (generated/c/{module}.c, "
             f"generated/python/{module}.py); joint coordinates in {q_unit}, joint "
             f"forces in {tau_unit}. Written by `deltagen report` from the generator's own "
             "SymPy derivation and the emitted kernels in generated/.", "",
             "## Parameters", "", *parameter_table(model, p), "",
             "## Derivation", "", *eqs, "",
             "## Operation counts of the emitted C", "", *operation_table(model), "",
             "## Verification on this robot", "", *verification_table(family, p), "",
             "## Workspace", "", *workspace_section(robot, name, out_dir, stem, rails), ""]
    path = out_dir / f"{stem}.md"
    path.write_text("\n".join(lines), encoding="utf-8")
    return path
