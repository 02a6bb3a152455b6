"""The forearms-as-rods model of the thesis, prefix ``delta_rod``: no mass lumping.

Bodies (rodriguez2012 section 2.2, its K_a, K_b, K_l, V_a, V_b, V_l in our
conventions; its theta_i is -q_i):

* arm i, a uniform rod with the elbow mass at l_a and the rotor on the axis:
  T = I_a q-dot_i^2 / 2, I_a = i_motor + l_a^2 (m_arm/3 + m_elbow);
  V = -g l_a (m_arm/2 + m_elbow) sin q_i  (its centre of mass is at height
  -(l_a/2) sin q_i, the elbow at -l_a sin q_i);
* forearm i, a uniform slender rod (both rods of the parallelogram together,
  mass m_forearm) between the elbow C_i and the plate joint B_i:
  T = m_forearm/6 (|v_C|^2 + v_C . v_B + |v_B|^2) (the integral of
  |(1 - s) v_C + s v_B|^2 m/2 over s in [0, 1]), V = m_forearm g (C_z + B_z)/2;
* the plate with the payload: T = m_p |X-dot|^2 / 2, V = m_p g z,
  m_p = m_plate + m_payload.

``r_forearm`` plays no part in this model.  The energies are linear in the
base parameters pi = (I_a, m_p, m_forearm, m_a r_a) with m_a r_a = l_a (m_arm/2
+ m_elbow): they are the placeholders of the energy model and the columns of
the identification regressor.  The kinematics kernels are those of the lumped
model; the dynamics kernels come out of the general Lagrange path (lagrange.py).

``model_from_energies(energy, prefix, module, title)`` does the same for any
``lagrange.EnergyModel``: a user who describes other bodies (a forearm with
heavy end fittings, a tool on the plate) gets the full kernel set, ready for
the emitters.
"""

from __future__ import annotations

import functools

import sympy as sp

from . import forces, geometry, identification, kernels, lagrange
from .kernels import KernelDef, ModelSpec, Port
from .program import Program
from .symbols import PARAMS, QD, XD, Q, X

#: Base parameters of the rod model (placeholders of its energies).
I_A, M_P, M_F, MR_A = sp.symbols("pi_I_a pi_m_p pi_m_f pi_mr_a", real=True)


def _parameters(prog: Program) -> dict[sp.Symbol, sp.Expr]:
    """pi(p): I_a (kg m^2), m_p (kg), m_forearm (kg), m_a r_a (kg m)."""
    p = PARAMS
    return {
        I_A: prog.define("I_a", p.i_motor + p.l_a ** 2 * (p.m_arm / 3 + p.m_elbow)),
        M_P: prog.define("m_p", p.m_plate + p.m_payload),
        M_F: p.m_forearm,
        MR_A: prog.define("mr_a", p.l_a * (p.m_arm / 2 + p.m_elbow)),
    }


def forearm_body(i: int) -> lagrange.Body:
    """Forearm i as a uniform slender rod from the elbow C_i to the plate joint B_i."""
    elbow = geometry.elbow(i, Q[i])
    plate = geometry.plate_joint(i, X)
    v_c, v_b = lagrange.point_velocity(elbow), lagrange.point_velocity(plate)
    assert v_b == XD, "the plate only translates"
    kinetic = M_F / 6 * (v_c.dot(v_c) + v_c.dot(v_b) + v_b.dot(v_b))
    return lagrange.Body(f"forearm{i}", kinetic, M_F * PARAMS.g * (elbow[2] + plate[2]) / 2)


def rod_energy_model() -> lagrange.EnergyModel:
    """Arms, forearms as rods, plate: the bodies of the module docstring."""
    g = PARAMS.g
    arms = tuple(lagrange.Body(f"arm{i}", I_A * QD[i] ** 2 / 2, -MR_A * g * sp.sin(Q[i]))
                 for i in range(3))
    plate = lagrange.Body("plate", M_P * XD.dot(XD) / 2, M_P * g * X[2])
    return lagrange.EnergyModel("rod", arms + tuple(forearm_body(i) for i in range(3))
                                + (plate,), (I_A, M_P, M_F, MR_A), _parameters)


ROD = rod_energy_model()
_KINEMATICS = ("ik", "fk", "jacobian", "jacobian_inverse", "singularity_measures", "jdot_qdot")
_EQUATION = "thesis eq. 2.4-2.14 carried through the closure (lagrange.py)"
_DOCS = {
    "mass_matrix": "Mass matrix M = G^T A G of the {} model, G = [1; J].",
    "coriolis": "Coriolis and centrifugal torques C(q, q-dot) q-dot of the {} model.",
    "coriolis_matrix": "Christoffel-form C(q, q-dot) = G^T (B G + A [0; J-dot]) of the {} model.",
    "gravity": "Gravity torque that holds the {} model still, dV/dq + J^T dV/dX.",
    "inverse_dynamics": "Inverse dynamics tau = M q-ddot + c + g of the {} model; "
                        "computes x = fk(q) itself.",
    "forward_dynamics": "Forward dynamics q-ddot = M^-1 (tau - c - g) of the {} model; "
                        "computes x = fk(q) itself.",
    "control_terms": "One control tick of the {} model: x = fk(q) and, at (q, x), J, M, c "
                     "and g as the separate kernels give them, from one pass.",
}


def energy_kernel_defs(energy: lagrange.EnergyModel) -> tuple[KernelDef, ...]:
    """The full kernel set of docs/model.md for any energy model: the
    kinematics kernels of the core, the dynamics through the Lagrange path, the
    forearm forces and (if the model has placeholders) the regressor."""
    by_name = {k.name: k for k in kernels.LUMPED_KERNELS}
    kin = tuple(by_name[n] for n in _KINEMATICS if n in by_name)
    dyn = tuple(KernelDef(name, by_name[name].inputs, by_name[name].outputs, _EQUATION,
                          _DOCS[name].format(energy.name), functools.partial(builder, energy))
                for name, builder in lagrange.DYNAMICS_BUILDERS.items())
    extra = [KernelDef("forearm_force", ("q", "qd", "qdd"), by_name["forearm_force"].outputs,
                       "thesis eq. 2.12 (Lagrange multipliers of the closure)",
                       f"Axial force of each forearm (tension positive), {energy.name} model; "
                       "computes x = fk(q) itself.",
                       functools.partial(forces.build_forearm_force, energy))]
    if energy.placeholders:
        names = ", ".join(identification.parameter_names(energy))
        extra.append(KernelDef(
            "regressor", ("q", "qd", "qdd"),
            (Port("Y", (3, len(energy.placeholders)), "SI", f"tau = Y pi, pi = ({names})"),),
            "tau linear in the base parameters (identification.py)",
            f"Identification regressor of the {energy.name} model; computes x = fk(q) itself.",
            functools.partial(identification.build_regressor, energy)))
    extra.append(KernelDef("control_terms", ("q", "qd"), kernels.CONTROL_OUTPUTS, _EQUATION,
                           _DOCS["control_terms"].format(energy.name),
                           functools.partial(lagrange.build_control_terms, energy)))
    return kin + dyn + tuple(extra)


def model_from_energies(energy: lagrange.EnergyModel, prefix: str, module: str,
                        title: str) -> ModelSpec:
    """A complete model (every kernel of ``energy_kernel_defs``) from bodies' energies,
    ready for ``lowering`` and the emitters (or ``derivatives.with_derivatives``)."""
    return ModelSpec(prefix=prefix, module=module, title=title,
                     kernels=tuple(kernels.build_kernel(k) for k in energy_kernel_defs(energy)))


def rod_model() -> ModelSpec:
    """The forearms-as-rods model (prefix ``delta_rod``, module ``delta_rod_model``)."""
    return model_from_energies(ROD, "delta_rod", "delta_rod_model",
                               "Delta model with forearms as uniform rods (thesis eq. 2.4-2.14)")
