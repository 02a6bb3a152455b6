"""The kernel set of a model whose dynamics come from bodies' energies (the
general Lagrange path of ``derivation.lagrange``): the rod model of the thesis,
and any ``lagrange.EnergyModel`` a user describes.
"""

from __future__ import annotations

import functools

from ..derivation import forces, identification, lagrange
from ..derivation.rod import ROD
from . import kernels
from .kernels import KernelDef, ModelSpec, Port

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
