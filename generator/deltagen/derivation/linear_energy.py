"""The linear Delta's lumped model as bodies' energies, for the Lagrange path (lagrange.py).

Each carriage T = m_c q-dot_i^2 / 2, V = m_c g q_i (m_c = m_carriage + r m_forearm);
the plate T = m_nt |X-dot|^2 / 2, V = m_nt g z.  The energies are linear in the
placeholders (m_c, m_nt), the base parameters of identification.
"""

from __future__ import annotations

import sympy as sp

from . import lagrange, linear_chain
from .descriptions import LINEAR
from .program import Program
from .symbols import LINEAR_PARAMS, QD, XD, Q, X

#: Base parameters of the linear lumped model: the carriage's and the plate's lumped masses.
M_C, M_NT = sp.symbols("pi_m_c pi_m_nt", real=True)


def _parameters(prog: Program) -> dict[sp.Symbol, sp.Expr]:
    """pi(p): m_c = m_carriage + r m_forearm (kg), m_nt (kg)."""
    lm = linear_chain.lumped_masses(prog)
    return {M_C: lm.i_b, M_NT: lm.m_nt}


def linear_energy_model() -> lagrange.EnergyModel:
    """The linear lumped model as bodies: carriage i T = m_c q-dot_i^2 / 2, V = m_c g q_i;
    the plate T = m_nt |X-dot|^2 / 2, V = m_nt g z.  Placeholders (m_c, m_nt)."""
    g = LINEAR_PARAMS.g
    carriages = tuple(lagrange.Body(f"carriage{i}", M_C * QD[i] ** 2 / 2, M_C * g * Q[i])
                      for i in range(3))
    plate = lagrange.Body("plate", M_NT * XD.dot(XD) / 2, M_NT * g * X[2])
    return lagrange.EnergyModel("linear lumped", carriages + (plate,), (M_C, M_NT),
                                _parameters, LINEAR)


LINEAR_ENERGY = linear_energy_model()
