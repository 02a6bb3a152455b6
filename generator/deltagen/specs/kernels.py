"""Kernel specifications: the typed form between derivation and emission.

Each kernel is a frozen ``KernelSpec`` (name, inputs, outputs, shapes, doc, the
straight-line program and its validity checks).  Most kernels have one output;
a fused kernel (``control_terms``) has several, computed by one program so that
the lowering's common-subexpression elimination shares their work.  A model registers all its
kernels first; the backends then emit the whole ``ModelSpec`` in one batch.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import sympy as sp

from ..derivation import (closure_checks, constrained, dynamics, forces, identification,
                          kinematics, lagrange)
from ..derivation.descriptions import ROTARY
from ..derivation.family import RobotDescription
from ..derivation.program import Check, Program
from ..derivation.symbols import QD, QDD, TAU, Q, X
from ..description import paramset


@dataclass(frozen=True)
class Port:
    """One argument or result: C name, shape, unit and meaning."""

    name: str
    shape: tuple[int, ...]
    unit: str
    doc: str

    @property
    def size(self) -> int:
        n = 1
        for d in self.shape:
            n *= d
        return n


@dataclass(frozen=True)
class KernelSpec:
    """A kernel ready for emission.

    ``output_exprs`` holds the row-major entries of every port of ``outputs``,
    one port after another (``output_slices`` gives each port's range).
    """

    name: str
    doc: str
    equation: str
    inputs: tuple[Port, ...]
    outputs: tuple[Port, ...]
    input_symbols: tuple[tuple[sp.Symbol, ...], ...]
    steps: tuple[tuple[sp.Symbol, sp.Expr], ...]
    output_exprs: tuple[sp.Expr, ...]
    checks: tuple[Check, ...]

    def __post_init__(self) -> None:
        if not self.outputs or sum(o.size for o in self.outputs) != len(self.output_exprs):
            raise ValueError(f"{self.name}: {len(self.output_exprs)} output entries for ports "
                             f"{[o.name for o in self.outputs]}")

    @property
    def output(self) -> Port:
        """The output port of a single-output kernel (fused kernels have several)."""
        if len(self.outputs) != 1:
            raise ValueError(f"{self.name} has {len(self.outputs)} outputs; use .outputs")
        return self.outputs[0]

    @property
    def output_size(self) -> int:
        """Entries of all outputs together."""
        return len(self.output_exprs)

    @property
    def output_slices(self) -> tuple[slice, ...]:
        """Where each port's entries sit in ``output_exprs``."""
        bounds, start = [], 0
        for o in self.outputs:
            bounds.append(slice(start, start + o.size))
            start += o.size
        return tuple(bounds)


@dataclass(frozen=True)
class ModelSpec:
    """All kernels of one model, emitted under ``prefix`` (C) and ``module`` (NumPy);
    ``parameters`` is its family's parameter set (the ``p`` of every kernel)."""

    prefix: str
    module: str
    title: str
    kernels: tuple[KernelSpec, ...]
    parameters: paramset.ParameterSet = paramset.ROTARY


P_PORT = Port("p", (12,), "SI", "robot parameters (delta_params)")
PORTS = {
    "q": Port("q", (3,), "rad", "joint angles"),
    "x": Port("x", (3,), "m", "plate position that goes with q (from fk)"),
    # ik's argument has the same C name but is a target, not a position that goes with q.
    "x_target": Port("x", (3,), "m", "plate position to reach"),
    "qd": Port("qd", (3,), "rad/s", "joint velocities"),
    "qdd": Port("qdd", (3,), "rad/s^2", "joint accelerations"),
    "tau": Port("tau", (3,), "N m", "motor torques"),
}
SYMBOLS = {"q": Q, "x": X, "x_target": X, "qd": QD, "qdd": QDD, "tau": TAU}
# Outputs that the fused control_terms shares with the separate kernels.
X_OUT = Port("x", (3,), "m", "plate position, below the elbows")
J_OUT = Port("J", (3, 3), "m/rad", "X-dot = J q-dot")
M_OUT = Port("M", (3, 3), "kg m^2", "symmetric positive definite")
C_OUT = Port("c", (3,), "N m", "C(q, q-dot) q-dot")
G_OUT = Port("g", (3,), "N m", "holding torque dV/dq")
CONTROL_OUTPUTS = (X_OUT, J_OUT, M_OUT, C_OUT, G_OUT)

# A builder returns the output matrix, or one matrix per port for a fused kernel, and the checks.
Builder = Callable[[Program], tuple[sp.Matrix | tuple[sp.Matrix, ...], list[Check]]]

# The builders below take the robot description (default: the rotary Delta);
# linear_kernels.py binds them to the linear one.


def _closure(prog: Program, serial: bool = False, parallel: bool = True, accuracy: int = 2,
             desc: RobotDescription = ROTARY):
    ct = kinematics.closure_terms(prog, Q, X, desc)
    return ct, closure_checks.closure_checks(prog, ct, serial=serial, parallel=parallel,
                                             accuracy=accuracy)


def _ik(prog: Program, desc: RobotDescription = ROTARY):
    return desc.inverse_kinematics(prog, X)


def _fk(prog: Program, desc: RobotDescription = ROTARY):
    return kinematics.forward_kinematics(prog, Q, desc)


def _jacobian(prog: Program, desc: RobotDescription = ROTARY):
    ct, checks = _closure(prog, desc=desc)
    return kinematics.jacobian(prog, ct), checks + [closure_checks.rank_check(ct)]


def _jacobian_inverse(prog: Program, desc: RobotDescription = ROTARY):
    ct, checks = _closure(prog, serial=True, parallel=False, accuracy=1, desc=desc)
    return kinematics.jacobian_inverse(prog, ct), checks


def _singularity_measures(prog: Program, desc: RobotDescription = ROTARY):
    ct = kinematics.closure_terms(prog, Q, X, desc)
    checks = closure_checks.closure_checks(prog, ct, serial=False, parallel=False, accuracy=1)
    return kinematics.singularity_measures(prog, ct), checks


def _jdot_qdot(prog: Program, desc: RobotDescription = ROTARY):
    ct, checks = _closure(prog, desc=desc)
    return kinematics.jdot_qdot(prog, ct, kinematics.jacobian(prog, ct), QD), checks


def _mass_matrix(prog: Program, desc: RobotDescription = ROTARY):
    ct, checks = _closure(prog, desc=desc)
    jac = kinematics.jacobian(prog, ct)
    m = dynamics.mass_matrix(prog, desc.lumped_masses(prog), jac)
    return m, checks + [constrained.mass_matrix_check(prog, m)]


def _coriolis(prog: Program, desc: RobotDescription = ROTARY):
    ct, checks = _closure(prog, desc=desc)
    jac = kinematics.jacobian(prog, ct)
    jdqd = kinematics.jdot_qdot(prog, ct, jac, QD)
    c = dynamics.coriolis(prog, desc.lumped_masses(prog), jac, jdqd)
    return c, checks + [closure_checks.rank_check(ct)]


def _coriolis_matrix(prog: Program, desc: RobotDescription = ROTARY):
    ct, checks = _closure(prog, desc=desc)
    jac = kinematics.jacobian(prog, ct)
    jdot = kinematics.jacobian_rate(prog, ct, jac, QD)
    cmat = dynamics.coriolis_matrix(prog, desc.lumped_masses(prog), jac, jdot)
    return cmat, checks + [closure_checks.rank_check(ct)]


def _gravity(prog: Program, desc: RobotDescription = ROTARY):
    ct, checks = _closure(prog, desc=desc)
    jac = kinematics.jacobian(prog, ct)
    lm = desc.lumped_masses(prog)
    g = dynamics.gravity(prog, lm, Q, X, jac)
    return g, checks + [closure_checks.rank_check(ct), _gravity_cancellation(ct, lm, g, jac)]


def _gravity_cancellation(ct, lm, g, jac):
    """g is not the cancelling sum of the arms' and the plate's weight (float only)."""
    return closure_checks.cancellation_check(
        ct, sum(sp.Abs(v) for v in g), dynamics.gravity_terms_bound(lm, ct.q, ct.x, jac),
        "g = dV/dq + J^T dV/dX")


def _fk_closure(prog: Program, accuracy: int = 2, desc: RobotDescription = ROTARY):
    """FK, then the closure terms at (q, fk(q)): the start of both dynamics kernels."""
    x, checks = kinematics.forward_kinematics(prog, Q, desc)
    ct = kinematics.closure_terms(prog, Q, x, desc)
    checks += closure_checks.closure_checks(prog, ct, serial=False, parallel=True,
                                            residual=False, accuracy=accuracy)
    return ct, desc.lumped_masses(prog), checks


def _inverse_dynamics(prog: Program, desc: RobotDescription = ROTARY):
    ct, lm, checks = _fk_closure(prog, desc=desc)
    terms = dynamics.virtual_work_terms(prog, lm, ct, QD, QDD)
    size, bound = dynamics.inverse_dynamics_sizes(prog, lm, ct, QDD, terms)
    return terms.tau, checks + [closure_checks.cancellation_check(
        ct, size, bound, "tau = I_b q-ddot + dV/dq + J^T (m_nt X-ddot + dV/dX)")]


def _control_terms(prog: Program, desc: RobotDescription = ROTARY):
    """x = fk(q) and, at (q, x), J, M, c and g from one program (one control tick).

    The checks are the union of the separate kernels' checks for the same q:
    fk's, the type-2 check at tol_parallel_fk (x comes from fk, as in
    inverse_dynamics), jacobian's rank check and mass_matrix's definiteness check.
    The closure residual
    check of the (q, x) kernels is left out: x = fk(q) closes the loops to round-off.
    """
    ct, lm, checks = _fk_closure(prog, desc=desc)
    jac = kinematics.jacobian(prog, ct)
    m = dynamics.mass_matrix(prog, lm, jac)
    jdqd = kinematics.jdot_qdot(prog, ct, jac, QD)
    c = dynamics.coriolis(prog, lm, jac, jdqd)
    g = dynamics.gravity(prog, lm, Q, ct.x, jac)
    return (ct.x, jac, m, c, g), checks + [closure_checks.rank_check(ct),
                                           constrained.mass_matrix_check(prog, m),
                                           _gravity_cancellation(ct, lm, g, jac)]


def _forward_dynamics(prog: Program):
    """Codourey's model as energies (lagrange.lumped_energy_model: A = diag(I_b 1, m_nt 1)),
    solved from the constrained equations (constrained.py)."""
    return lagrange.build_forward_dynamics(lagrange.lumped_energy_model(), prog)


@dataclass(frozen=True)
class KernelDef:
    """What a model declares per kernel before derivation."""

    name: str
    inputs: tuple[str, ...]
    outputs: tuple[Port, ...]
    equation: str
    doc: str
    build: Builder

    @property
    def output(self) -> Port:
        """The output port of a single-output kernel."""
        if len(self.outputs) != 1:
            raise ValueError(f"{self.name} has {len(self.outputs)} outputs; use .outputs")
        return self.outputs[0]


LUMPED_KERNELS: tuple[KernelDef, ...] = (
    KernelDef("ik", ("x_target",), (Port("q", (3,), "rad", "joint angles, elbows out"),),
              "docs/model.md 'Working modes'; thesis eq. 1.10-1.11",
              "Inverse kinematics: joint angles that place the plate at x.", _ik),
    KernelDef("fk", ("q",), (X_OUT,),
              "Codourey eq. 5-7 (sphere intersection)",
              "Forward kinematics: plate position for joint angles q.", _fk),
    KernelDef("jacobian", ("q", "x"), (J_OUT,),
              "Codourey eq. 12-13", "Jacobian J = -(dPhi/dX)^-1 dPhi/dq.", _jacobian),
    KernelDef("jacobian_inverse", ("q", "x"),
              (Port("Jinv", (3, 3), "rad/m", "q-dot = J^-1 X-dot"),),
              "thesis eq. 2.3 (J_theta(x))",
              "Inverse Jacobian -(dPhi/dq)^-1 dPhi/dX, without inverting J.", _jacobian_inverse),
    KernelDef("singularity_measures", ("q", "x"),
              (Port("mu", (3,), "1", "[type-1 min |s_i.b_i|/(l_a l_b), type-2 |det S|/l_b^3, "
                   "1/(|J|_F |J^-1|_F)], 0 at a singularity"),),
              "Codourey eq. 12-13 (the two factors of J)",
              "Distances to the serial and parallel singularities and the conditioning of J, "
              "so a controller can slow down before reaching them.", _singularity_measures),
    KernelDef("jdot_qdot", ("q", "x", "qd"),
              (Port("a", (3,), "m/s^2", "X-ddot - J q-ddot"),),
              "Codourey eq. 14, 25",
              "Velocity-product acceleration J-dot q-dot of the plate.", _jdot_qdot),
    KernelDef("mass_matrix", ("q", "x"), (M_OUT,),
              "Codourey eq. 27a, 34", "Mass matrix M = I_b 1 + m_nt J^T J.", _mass_matrix),
    KernelDef("coriolis", ("q", "x", "qd"), (C_OUT,),
              "Codourey eq. 27b", "Coriolis and centrifugal torques m_nt J^T J-dot q-dot.",
              _coriolis),
    KernelDef("coriolis_matrix", ("q", "x", "qd"),
              (Port("C", (3, 3), "N m s", "Christoffel form, C q-dot = c, M-dot - 2C skew"),),
              "Codourey eq. 27b (factored)", "Christoffel-form C(q, q-dot) = m_nt J^T J-dot.",
              _coriolis_matrix),
    KernelDef("gravity", ("q", "x"), (G_OUT,),
              "Codourey eq. 27c", "Gravity torque that holds the robot still.", _gravity),
    KernelDef("inverse_dynamics", ("q", "qd", "qdd"),
              (Port("tau", (3,), "N m", "motor torques"),),
              "Codourey eq. 24, 27",
              "Inverse dynamics tau = M q-ddot + c + g; computes x = fk(q) itself.",
              _inverse_dynamics),
    KernelDef("forward_dynamics", ("q", "qd", "tau"),
              (Port("qdd", (3,), "rad/s^2", "joint accelerations"),),
              "Codourey eq. 27 solved for q-ddot",
              "Forward dynamics q-ddot = M^-1 (tau - c - g); computes x = fk(q) itself.",
              _forward_dynamics),
    KernelDef("forearm_force", ("q", "qd", "qdd"),
              (Port("f", (3,), "N", "axial force of each forearm, tension positive"),),
              "thesis eq. 2.12 (Lagrange multipliers of the closure)",
              "Axial force of each (massless) forearm, tension positive; computes x = fk(q) "
              "itself.", forces.build_lumped_forearm_force),
    KernelDef("regressor", ("q", "qd", "qdd"),
              (Port("Y", (3, 3), "SI", "tau = Y pi, pi = (I_b, m_nt, m_b r_Gb)"),),
              "Codourey eq. 24 linear in eq. 16-18 (identification.py)",
              "Identification regressor: tau = Y pi; computes x = fk(q) itself.",
              identification.build_lumped_regressor),
    KernelDef("control_terms", ("q", "qd"), CONTROL_OUTPUTS,
              "Codourey eq. 5-7, 12-13, 27a-c",
              "One control tick: x = fk(q) and, at (q, x), the Jacobian, mass matrix, "
              "Coriolis and gravity torques, as the separate kernels give them, from one pass.",
              _control_terms),
)


def parameter_port(desc: RobotDescription) -> Port:
    """The ``p`` port of a family's kernels (P_PORT for the rotary Delta)."""
    if desc is ROTARY:
        return P_PORT
    return Port("p", (desc.parameters.size,), "SI",
                f"robot parameters ({desc.parameters.struct()})")


def build_kernel(kdef: KernelDef, desc: RobotDescription = ROTARY,
                 ports: dict[str, Port] | None = None,
                 symbols: dict[str, tuple[sp.Symbol, ...]] | None = None) -> KernelSpec:
    """Derive one kernel: run its builder on a fresh program and freeze the result.

    ``desc`` gives the parameter symbols of ``p``; ``ports`` the state ports by
    name (default ``PORTS``, the rotary Delta's units); ``symbols`` the state
    symbols by port name (default ``SYMBOLS``, 3-vectors; the four-axis Delta's
    are 4-vectors)."""
    ports = PORTS if ports is None else ports
    symbols = SYMBOLS if symbols is None else symbols
    prog = Program()
    out, checks = kdef.build(prog)
    mats = out if isinstance(out, tuple) else (out,)
    if [m.shape[0] * m.shape[1] for m in mats] != [o.size for o in kdef.outputs]:
        raise ValueError(f"{kdef.name}: builder outputs {[m.shape for m in mats]} do not match "
                         f"ports {[o.shape for o in kdef.outputs]}")
    flat = tuple(m[i, j] for m in mats for i in range(m.shape[0]) for j in range(m.shape[1]))
    return KernelSpec(
        name=kdef.name, doc=kdef.doc, equation=kdef.equation,
        inputs=(parameter_port(desc),) + tuple(ports[n] for n in kdef.inputs),
        outputs=kdef.outputs,
        input_symbols=(tuple(desc.params.vec),) + tuple(tuple(symbols[n]) for n in kdef.inputs),
        steps=tuple(prog.steps), output_exprs=flat, checks=tuple(checks))


def lumped_model() -> ModelSpec:
    """Codourey's lumped-mass model, the default model (prefix ``delta``)."""
    return ModelSpec(prefix="delta", module="delta_model",
                     title="Codourey's lumped-mass Delta model",
                     kernels=tuple(build_kernel(k) for k in LUMPED_KERNELS))
