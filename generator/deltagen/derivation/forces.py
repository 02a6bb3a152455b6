"""Axial forces in the forearms: the Lagrange multipliers of the closure (thesis eq. 2.12).

The constraint force that forearm i's closure Phi_i = |s_i|^2 - l_b^2 puts on
the plate is Phi_X,i^T lambda_i = 2 lambda_i s_i, s_i = B_i - C_i pointing from
the elbow to the plate.  A forearm in tension pulls the plate towards the
elbow, so the axial force, tension positive, is

    f_i = -2 l_b lambda_i   (N),   lambda = (1/2) S^-T (A y-ddot + B y-dot + dV/dy)_X.

Meaning per model:

* lumped model: the forearm is massless between the two lumped masses, so
  f_i is the force in the rod, the same at both joints;
* rod model: a massive rod's axial force varies along it, and its joints also
  carry the rod's own inertia and weight.  The force forearm i puts on the
  plate is F_i = -f_i e_i - m_f (a_C/6 + a_B/3 + g z-hat/2), e_i = s_i / l_b
  (the X rows of eq. 2.4 with the rod energy; the rod's moment balance about
  the elbow makes F_i + m_f (...) lie along e_i).  In statics f_i is exactly
  the axial force at the middle of the rod.

A real forearm pair is held on its balls by springs: a tension above their
preload pulls a joint apart.
"""

from __future__ import annotations

import sympy as sp

from . import lagrange
from .program import Program
from .symbols import PARAMS, QDD


def forearm_forces(prog: Program, et: lagrange.EnergyTerms, ct, qdd: sp.Matrix) -> sp.Matrix:
    """f = -2 l_b lambda (3,), N, tension positive, from the closure multipliers."""
    lam = lagrange.closure_multipliers(prog, et, ct, qdd)
    return prog.define_matrix("f", -2 * PARAMS.l_b * lam)


def build_forearm_force(model: lagrange.EnergyModel, prog: Program) -> lagrange.Built:
    """Kernel body of f(q, q-dot, q-ddot), x = fk(q); checks as inverse dynamics."""
    ct, checks = lagrange.closure_at_fk(prog, model.description)
    et = lagrange.energy_terms(prog, model, ct.x)
    return forearm_forces(prog, et, ct, QDD), checks


def build_lumped_forearm_force(prog: Program) -> lagrange.Built:
    """Kernel body of the lumped model's forearm forces (Codourey's bodies as energies)."""
    return build_forearm_force(lagrange.lumped_energy_model(), prog)
