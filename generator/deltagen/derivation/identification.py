"""Identification: the regressor Y(q, q-dot, q-ddot) with tau = Y pi, and least squares.

Each energy model is written linear in its placeholders pi (its base
parameters), and so is everything Lagrange's equations make of it (thesis eq.
2.4: M, C and g are linear in the energies).  Column k of Y is therefore the
inverse dynamics of the same model with pi = e_k (the k-th unit vector):

    tau = sum_k Y[:, k] pi_k,   Y[:, k] = G^T (A_k y-ddot + B_k y-dot + dV_k/dy).

Base parameters: lumped model pi = (I_b, m_nt, m_b r_Gb) (Codourey eq. 16-18);
rod model pi = (I_a, m_p, m_forearm, m_a r_a) (rod.py).  Masses that enter
only through these sums (i_motor, m_arm, m_elbow; m_plate and m_payload)
cannot be told apart by any motion; the sets are minimal, which the tests
show by the rank of stacked regressors.

``identify`` stacks sampled (Y, tau), scales the columns to unit norm, solves
the least-squares problem by SVD and reports the condition number, the
residual and the standard errors (sigma^2 (W^T W)^-1, sigma^2 = |r|^2/(n - k)).
A built robot's torques also carry joint friction, which the rigid-body
models lack: ``identify_with_model(..., friction=True)`` fits a viscous and a
Coulomb coefficient beside pi.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from . import lagrange
from .program import Program
from .symbols import QDD

#: Above this condition number of the column-scaled regressor, the data do not
#: determine the parameters (12 of 16 digits would be lost).
MAX_CONDITION = 1e10


def check_linear(model: lagrange.EnergyModel) -> None:
    """Raise ValueError naming the body whose energies are not linear in the placeholders."""
    zero = {ph: 0 for ph in model.placeholders}
    for body in model.bodies:
        for label, e in (("kinetic", body.kinetic), ("potential", body.potential)):
            bad = sp.expand(e.xreplace(zero)) != 0 or any(
                sp.expand(sp.diff(e, a, b)) != 0
                for a in model.placeholders for b in model.placeholders)
            if bad:
                raise ValueError(f"body {body.name!r}: {label} energy is not linear in "
                                 f"{', '.join(map(str, model.placeholders))}")


def parameter_names(model: lagrange.EnergyModel) -> tuple[str, ...]:
    """Names of the base parameters (placeholders without their ``pi_`` prefix)."""
    return tuple(str(ph).removeprefix("pi_") for ph in model.placeholders)


def build_regressor(model: lagrange.EnergyModel, prog: Program) -> lagrange.Built:
    """Kernel body of Y(q, q-dot, q-ddot) (3, k), x = fk(q); checks as inverse dynamics."""
    check_linear(model)
    ct, checks = lagrange.closure_at_fk(prog, model.description)
    yd, ydd = lagrange.rates(prog, ct, QDD)
    cols = []
    for k in range(len(model.placeholders)):
        unit = {ph: sp.Integer(int(j == k)) for j, ph in enumerate(model.placeholders)}
        et = lagrange.energy_terms(prog, model, ct.x, unit)
        cols.append(lagrange.project(prog, ct, f"Y{k}", lagrange.force_vector(prog, et, yd, ydd)))
    return sp.Matrix.hstack(*cols), checks


def build_lumped_regressor(prog: Program) -> lagrange.Built:
    """Kernel body of the lumped model's regressor, pi = (I_b, m_nt, m_b r_Gb)."""
    return build_regressor(lagrange.lumped_energy_model(), prog)


def base_parameters(model: lagrange.EnergyModel, p) -> np.ndarray:
    """pi(p) of the model for the parameters p of its family, evaluated from the same
    SymPy definitions the kernels use (k,)."""
    p = tuple(float(v) for v in p)
    family = model.description
    if len(p) != family.parameters.size:
        raise ValueError(f"p has {len(p)} entries, expected {family.parameters.size}")
    for problem in family.parameters.problems(p):
        raise ValueError(problem)
    prog = Program()
    values = model.parameters(prog)
    env: dict[sp.Symbol, sp.Expr] = {s: sp.Float(v, 17) for s, v in zip(family.params.vec, p)}
    for sym, expr in prog.steps:
        env[sym] = expr.xreplace(env)
    return np.array([float(sp.sympify(values[ph]).xreplace(env)) for ph in model.placeholders])


@dataclass(frozen=True)
class Identification:
    """Result of ``identify``: estimate (k,), its standard errors (k,), the condition
    number of the column-scaled stacked regressor, the residual RMS (N m) and
    |Y pi - tau| / |tau|, over ``samples`` states."""

    names: tuple[str, ...]
    estimate: np.ndarray
    std_error: np.ndarray
    condition: float
    residual_rms: float
    relative_residual: float
    samples: int

    def report(self) -> str:
        """A few lines for a human: one parameter per line, then the fit."""
        lines = [f"{n:<12} {v: .6g} +- {e:.2g}"
                 for n, v, e in zip(self.names, self.estimate, self.std_error)]
        lines.append(f"condition {self.condition:.3g}, residual RMS {self.residual_rms:.3g} "
                     f"N m ({100 * self.relative_residual:.3g} % of |tau|), "
                     f"{self.samples} samples")
        return "\n".join(lines)


def identify(regressor, tau, names: tuple[str, ...]) -> Identification:
    """Least-squares pi minimising |Y pi - tau| over samples.

    regressor: (n, 3, k) values of Y; tau: (n, 3) measured torques (N m);
    names: the k parameter names.  Raises ValueError for mismatched shapes,
    non-finite samples, or a regressor whose scaled condition number exceeds
    MAX_CONDITION (the trajectory does not excite every parameter).
    """
    y = np.asarray(regressor, dtype=float)
    t = np.asarray(tau, dtype=float)
    if y.ndim != 3 or y.shape[1] != 3 or y.shape[2] != len(names) or t.shape != y.shape[:2]:
        raise ValueError(f"regressor {y.shape} and tau {t.shape} must be (n, 3, {len(names)}) "
                         "and (n, 3)")
    bad = ~(np.isfinite(y).all(axis=(1, 2)) & np.isfinite(t).all(axis=1))
    if bad.any():
        raise ValueError(f"{int(bad.sum())} of {len(t)} samples are not finite "
                         f"(first at index {int(np.argmax(bad))}): drop invalid states first")
    w = y.reshape(-1, len(names))
    rhs = t.reshape(-1)
    scale = np.linalg.norm(w, axis=0)
    scale[scale == 0] = 1.0
    u, s, vt = np.linalg.svd(w / scale, full_matrices=False)
    condition = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    if not condition <= MAX_CONDITION:
        raise ValueError(f"scaled regressor condition number {condition:.3g} > "
                         f"{MAX_CONDITION:g}: the data do not excite {', '.join(names)}")
    est = (vt.T @ ((u.T @ rhs) / s)) / scale
    r = w @ est - rhs
    dof = max(len(rhs) - len(names), 1)
    sigma2 = float(r @ r) / dof
    cov = (vt.T / s ** 2) @ vt / np.outer(scale, scale) * sigma2
    return Identification(tuple(names), est, np.sqrt(np.diag(cov)), condition,
                          float(np.sqrt(np.mean(r ** 2))),
                          float(np.linalg.norm(r) / np.linalg.norm(rhs)), len(t))


FRICTION_NAMES = ("f_viscous", "f_coulomb")


def friction_columns(qd) -> np.ndarray:
    """Regressor columns of joint friction tau_f = f_v q-dot + f_c sign(q-dot), the
    same f_v (N m s/rad) and f_c (N m) on every motor: (n, 3, 2).  A built robot's
    torques carry it; the rigid-body models do not."""
    qd = np.asarray(qd, dtype=float)
    return np.stack([qd, np.sign(qd)], axis=-1)


def identify_with_model(module, p, q, qd, qdd, tau, names: tuple[str, ...],
                        friction: bool = False) -> Identification:
    """``identify`` with Y from an emitted module's ``regressor`` kernel.

    p: the twelve parameters; only the geometry and g enter Y (masses may be any
    valid guess).  q, qd, qdd, tau: (n, 3) samples of a trajectory.  friction:
    also fit f_v and f_c (``friction_columns``), appended to the names.
    """
    y = module.regressor(p, q, qd, qdd)
    if friction:
        return identify(np.concatenate([y, friction_columns(qd)], axis=-1), tau,
                        tuple(names) + FRICTION_NAMES)
    return identify(y, tau, names)
