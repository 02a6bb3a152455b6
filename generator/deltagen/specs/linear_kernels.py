"""The linear Delta's kernels (prefix ``delta_linear``): the rotary kernels' builders on the
linear description, with the joint space in metres and newtons.

Kinematics from the closure (kinematics.py with ``descriptions.LINEAR``); the lumped
dynamics by virtual work as in Codourey's model (dynamics.py): M = m_c 1 +
m_nt J^T J, c = m_nt J^T J-dot q-dot, g = m_c g (1, 1, 1) + J^T (0, 0, m_nt g),
m_c = m_carriage + r m_forearm; forward dynamics, forearm forces and the
regressor from the same bodies as energies (linear_energy.py, lagrange.py): each carriage
T = m_c q-dot_i^2 / 2, V = m_c g q_i, the plate T = m_nt |X-dot|^2 / 2,
V = m_nt g z.  Units: q in m, tau in N, J and J^-1 dimensionless, M in kg.
"""

from __future__ import annotations

import functools

from ..derivation import forces, identification, lagrange
from ..derivation.descriptions import LINEAR
from ..derivation.linear_energy import LINEAR_ENERGY
from . import kernels
from .kernels import KernelDef, ModelSpec, Port


U = LINEAR.units
PORTS = {
    "q": Port("q", (3,), U.q, "carriage heights above z = 0"),
    "x": Port("x", (3,), "m", "plate position that goes with q (from fk)"),
    "x_target": Port("x", (3,), "m", "plate position to reach"),
    "qd": Port("qd", (3,), U.qd, "carriage velocities"),
    "qdd": Port("qdd", (3,), U.qdd, "carriage accelerations"),
    "tau": Port("tau", (3,), U.tau, "carriage forces along the rails, positive up"),
}
X_OUT = Port("x", (3,), "m", "plate position, below the carriages")
J_OUT = Port("J", (3, 3), U.jacobian, "X-dot = J q-dot")
M_OUT = Port("M", (3, 3), U.mass, "symmetric positive definite")
C_OUT = Port("c", (3,), U.tau, "C(q, q-dot) q-dot")
G_OUT = Port("g", (3,), U.tau, "holding force dV/dq")
_FK_INSIDE = "; computes x = fk(q) itself."


def _bound(builder):
    """A rotary builder of kernels.py bound to the linear description."""
    return functools.partial(builder, desc=LINEAR)


def _energy(builder):
    """A builder over the linear bodies' energies (lagrange.py, forces.py, identification.py)."""
    return functools.partial(builder, LINEAR_ENERGY)


LINEAR_KERNELS: tuple[KernelDef, ...] = (
    KernelDef("ik", ("x_target",), (Port("q", (3,), U.q, "carriage heights, carriages above "
                                         "the plate"),),
              "docs/linear-delta.md 'Kinematics'",
              "Inverse kinematics: carriage heights that place the plate at x.",
              _bound(kernels._ik)),
    KernelDef("fk", ("q",), (X_OUT,), "sphere intersection, as Codourey eq. 5-7",
              "Forward kinematics: plate position for carriage heights q.", _bound(kernels._fk)),
    KernelDef("jacobian", ("q", "x"), (J_OUT,), "Codourey eq. 12-13 on the rails",
              "Jacobian J = -(dPhi/dX)^-1 dPhi/dq.", _bound(kernels._jacobian)),
    KernelDef("jacobian_inverse", ("q", "x"),
              (Port("Jinv", (3, 3), U.jacobian_inverse, "q-dot = J^-1 X-dot"),),
              "thesis eq. 2.3 on the rails",
              "Inverse Jacobian -(dPhi/dq)^-1 dPhi/dX, without inverting J.",
              _bound(kernels._jacobian_inverse)),
    KernelDef("singularity_measures", ("q", "x"),
              (Port("mu", (3,), "1", "[type-1 min |s_i.b_i|/l_b (cosine between forearm and "
                   "rail), type-2 |det S|/l_b^3, 1/(|J|_F |J^-1|_F)], 0 at a singularity"),),
              "Codourey eq. 12-13 (the two factors of J)",
              "Distances to the serial and parallel singularities and the conditioning of J, "
              "so a controller can slow down before reaching them.",
              _bound(kernels._singularity_measures)),
    KernelDef("jdot_qdot", ("q", "x", "qd"), (Port("a", (3,), "m/s^2", "X-ddot - J q-ddot"),),
              "Codourey eq. 14, 25", "Velocity-product acceleration J-dot q-dot of the plate.",
              _bound(kernels._jdot_qdot)),
    KernelDef("mass_matrix", ("q", "x"), (M_OUT,), "Codourey eq. 27a, 34 on the rails",
              "Mass matrix M = m_c 1 + m_nt J^T J.", _bound(kernels._mass_matrix)),
    KernelDef("coriolis", ("q", "x", "qd"), (C_OUT,), "Codourey eq. 27b",
              "Coriolis and centrifugal forces m_nt J^T J-dot q-dot.", _bound(kernels._coriolis)),
    KernelDef("coriolis_matrix", ("q", "x", "qd"),
              (Port("C", (3, 3), U.coriolis_matrix,
                    "Christoffel form, C q-dot = c, M-dot - 2C skew"),),
              "Codourey eq. 27b (factored)", "Christoffel-form C(q, q-dot) = m_nt J^T J-dot.",
              _bound(kernels._coriolis_matrix)),
    KernelDef("gravity", ("q", "x"), (G_OUT,), "Codourey eq. 27c on the rails",
              "Gravity forces that hold the robot still, m_c g + J^T (0, 0, m_nt g).",
              _bound(kernels._gravity)),
    KernelDef("inverse_dynamics", ("q", "qd", "qdd"), (Port("tau", (3,), U.tau, U.actuators),),
              "Codourey eq. 24, 27", "Inverse dynamics tau = M q-ddot + c + g" + _FK_INSIDE,
              _bound(kernels._inverse_dynamics)),
    KernelDef("forward_dynamics", ("q", "qd", "tau"),
              (Port("qdd", (3,), U.qdd, "carriage accelerations"),),
              "Codourey eq. 27 solved for q-ddot (constrained equations)",
              "Forward dynamics q-ddot = M^-1 (tau - c - g)" + _FK_INSIDE,
              _energy(lagrange.build_forward_dynamics)),
    KernelDef("forearm_force", ("q", "qd", "qdd"),
              (Port("f", (3,), "N", "axial force of each forearm, tension positive"),),
              "thesis eq. 2.12 (Lagrange multipliers of the closure)",
              "Axial force of each (massless) forearm, tension positive" + _FK_INSIDE,
              _energy(forces.build_forearm_force)),
    KernelDef("regressor", ("q", "qd", "qdd"),
              (Port("Y", (3, 2), "SI", "tau = Y pi, pi = (m_c, m_nt)"),),
              "tau linear in the base parameters (identification.py)",
              "Identification regressor: tau = Y pi" + _FK_INSIDE,
              _energy(identification.build_regressor)),
    KernelDef("control_terms", ("q", "qd"), (X_OUT, J_OUT, M_OUT, C_OUT, G_OUT),
              "Codourey eq. 5-7, 12-13, 27a-c on the rails",
              "One control tick: x = fk(q) and, at (q, x), the Jacobian, mass matrix, "
              "Coriolis and gravity forces, as the separate kernels give them, from one pass.",
              _bound(kernels._control_terms)),
)

#: The derivative kernels' ports in the linear units.
DTAU_PORT = Port("dtau", (3, 3, 3), "SI",
                 "[0] d tau/dq (N/m), [1] d tau/dq-dot (N s/m), [2] d tau/dq-ddot = M (kg)")
DQDD_PORT = Port("dqdd", (3, 3, 3), "SI",
                 "[0] d q-ddot/dq (1/s^2), [1] d q-ddot/dq-dot (1/s), [2] d q-ddot/dtau = M^-1 "
                 "(1/kg)")


def linear_model() -> ModelSpec:
    """The linear Delta's lumped-mass model (prefix ``delta_linear``)."""
    return ModelSpec(prefix="delta_linear", module="delta_linear_model",
                     title="Linear Delta (three vertical rails), lumped-mass model",
                     kernels=tuple(kernels.build_kernel(k, LINEAR, PORTS)
                                   for k in LINEAR_KERNELS),
                     parameters=LINEAR.parameters)
