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

``specs.energy_kernels.model_from_energies(energy, prefix, module, title)``
makes a model of any ``lagrange.EnergyModel``: a user who describes other bodies (a forearm with
heavy end fittings, a tool on the plate) gets the full kernel set, ready for
the emitters.
"""

from __future__ import annotations

import sympy as sp

from . import geometry, lagrange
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
