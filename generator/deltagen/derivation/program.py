"""Straight-line programs of SymPy assignments.

A kernel is derived as an ordered list of assignments ``symbol = expression``
whose right-hand sides refer to inputs and to earlier symbols.  Keeping the
intermediate quantities (s_i, b_i, determinants, cofactors) as named symbols is
what keeps the emitted code short: SymPy never expands a symbolic 3x3 inverse.
Lowering (CasADi) and printing (NumPy) walk the same list in order.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

# Status codes shared by every backend, re-exported for the derivation modules.
from ..status import BAD_INPUT, OK, SINGULAR, STATUS_NAMES, UNREACHABLE  # noqa: F401


@dataclass
class Program:
    """An ordered list of assignments with unique, readable symbol names."""

    steps: list[tuple[sp.Symbol, sp.Expr]] = field(default_factory=list)
    _names: set[str] = field(default_factory=set)

    def _fresh(self, name: str) -> sp.Symbol:
        candidate, k = name, 1
        while candidate in self._names:
            k += 1
            candidate = f"{name}_{k}"
        self._names.add(candidate)
        return sp.Symbol(candidate, real=True)

    def define(self, name: str, expr: sp.Expr) -> sp.Expr:
        """Assign ``expr`` to a new symbol and return it (constants and symbols pass through)."""
        expr = sp.sympify(expr)
        if expr.is_Atom:
            return expr
        sym = self._fresh(name)
        self.steps.append((sym, expr))
        return sym

    def define_matrix(self, name: str, mat: sp.Matrix) -> sp.Matrix:
        """Assign every entry of ``mat`` (entry names ``name_ij`` or ``name_i``)."""
        rows, cols = mat.shape
        out = sp.zeros(rows, cols)
        for i in range(rows):
            for j in range(cols):
                suffix = f"{i}{j}" if cols > 1 else f"{i}"
                out[i, j] = self.define(f"{name}_{suffix}", mat[i, j])
        return out


@dataclass(frozen=True)
class Inverse3:
    """The inverse of a 3x3 matrix kept as adjugate / determinant.

    ``adj`` holds cofactor symbols, ``det`` the determinant symbol and
    ``inv_det`` its reciprocal, so that A^-1 B = adj B * inv_det costs one
    division for any right-hand side B.
    """

    adj: sp.Matrix
    det: sp.Expr
    inv_det: sp.Expr

    def solve(self, prog: Program, name: str, rhs: sp.Matrix) -> sp.Matrix:
        """A^-1 rhs as new symbols (shape of rhs)."""
        return prog.define_matrix(name, (self.adj * rhs) * self.inv_det)

    def neg_solve(self, prog: Program, name: str, rhs: sp.Matrix) -> sp.Matrix:
        """-A^-1 rhs, the sign folded into the reciprocal (one negation, not one per entry)."""
        neg = prog.define(f"{name}_neg_inv_det", -self.inv_det)
        return prog.define_matrix(name, (self.adj * rhs) * neg)


def inverse3(prog: Program, name: str, a: sp.Matrix) -> Inverse3:
    """Cofactors, determinant (Laplace along the first row) and its reciprocal."""
    assert a.shape == (3, 3)
    adj = prog.define_matrix(f"{name}_adj", a.adjugate())
    det = prog.define(f"{name}_det", sum(a[0, k] * adj[k, 0] for k in range(3)))
    inv_det = prog.define(f"{name}_inv_det", 1 / det)
    return Inverse3(adj=adj, det=det, inv_det=inv_det)


def time_derivative(expr: sp.Expr, coords: list[sp.Symbol], rates: list[sp.Expr]) -> sp.Expr:
    """d/dt expr = sum_k d expr / d coord_k * rate_k (chain rule)."""
    return sp.expand(sum(sp.diff(expr, c) * r for c, r in zip(coords, rates)))




@dataclass(frozen=True)
class Check:
    """A validity condition of a kernel: the state is valid iff every value >= threshold.

    Values are written scaled (e.g. |det S| - tol l_b^3 >= 0 rather than
    |det S| / l_b^3 >= tol) so that checks cost no division.  A NaN value fails.  ``status`` is returned when the condition fails; the
    checks of a kernel are tested in order and the first failing one wins.
    """

    name: str
    values: tuple[sp.Expr, ...]
    threshold: float
    status: int
    doc: str


@dataclass(frozen=True)
class ToleranceSymbols:
    """The thresholds as symbols: derivations use these, emitters bind numbers to them.

    ``ik_reach``, ``fk_parallel``, ``accuracy`` and ``consistency`` are the
    accuracy checks of single precision (``Tolerances``): a check that uses one
    of them is left out of a flavour that binds it to None.
    """

    singular: sp.Symbol = sp.Symbol("tol_singular", positive=True)
    closure: sp.Symbol = sp.Symbol("tol_closure", positive=True)
    fold: sp.Symbol = sp.Symbol("tol_fold", positive=True)
    reach: sp.Symbol = sp.Symbol("tol_reach", positive=True)
    parallel_fk: sp.Symbol = sp.Symbol("tol_parallel_fk", positive=True)
    rank_fold: sp.Symbol = sp.Symbol("tol_rank_fold", positive=True)
    definite: sp.Symbol = sp.Symbol("tol_definite", positive=True)
    metric: sp.Symbol = sp.Symbol("tol_metric", positive=True)
    ik_reach: sp.Symbol = sp.Symbol("tol_ik_reach", positive=True)
    fk_parallel: sp.Symbol = sp.Symbol("tol_fk_parallel", positive=True)
    accuracy: sp.Symbol = sp.Symbol("tol_accuracy", positive=True)
    consistency: sp.Symbol = sp.Symbol("tol_consistency", positive=True)


TOL = ToleranceSymbols()


@dataclass(frozen=True)
class Tolerances:
    """Dimensionless thresholds of the validity checks (independent of units and size).

    Each is derived from an error model of what it guards (docs/accuracy.md) so
    that a state that passes every check of a double kernel gets its output to a
    normwise relative error of at most 1e-6:

    singular: smallest accepted singularity measure of a kernel that takes x
    (type 1: |s_i.b_i| / (l_a l_b), type 2: |det S| / l_b^3), of ik's distance
    to the motor axis and of fk's collinearity of the sphere centres.  Given x,
    the solves with S or D lose ~ eps / measure, 2e-10 at the threshold.  Also
    the smallest accepted LDL^T pivot ratio of the constrained forward dynamics.
    closure: largest accepted |Phi_i| / l_b^2 for a plate position handed in with q.
    fold: smallest accepted height of fk's plate above the plane of the sphere
    centres, sqrt(h^2) / l_b.  There the two assembly modes merge; h^2 = l_b^2 -
    |o|^2 is a difference of numbers ~ l_b^2, so x carries an error
    ~ eps l_b^2 / h = eps l_b / (h / l_b) along the plane's normal: 2e-9 l_b
    at 1e-7.  As for ``reach``, it must exceed sqrt(4 eps) = 3e-8 so that a
    computed h^2 > 0 never stands for a true h^2 < 0 (spheres that do not meet).
    reach: smallest accepted w / rho of ik, w = sqrt(A^2 + B^2 - C^2), rho =
    sqrt(A^2 + B^2): at the reach limit (a type-1 singularity) the elbow-out and
    elbow-in roots merge, and A^2 + B^2 - C^2, a difference of numbers ~ rho^2,
    carries an error ~ 4 eps rho^2, so q carries ~ 2 eps rho / w: 4e-9 rad at
    1e-7.  The bound must also exceed sqrt(4 eps) = 3e-8, or a computed
    A^2 + B^2 - C^2 >= 0 could stand for a true negative (no root at all).
    parallel_fk: smallest accepted type-2 measure of a kernel that computes x =
    fk(q) itself.  fk's error along the normal, ~ eps l_b / mu_2, moves the
    smallest singular value of S (~ mu_2 l_b) by a relative eps / mu_2^2, and
    every quantity that goes through S^-1 (J, X-dot, J-dot q-dot) inherits it:
    2.2e-8 at 1e-4.
    rank_fold: smallest accepted product mu_r mu2 of a kernel that computes x = fk(q),
    mu_r = sqrt(sum_i (s_i.b_i)^2) / (l_a l_b): where every arm is near type 1 and the
    plate near the fold at once, c and J-dot q-dot move with fk's error by up to
    36 eps / (mu_r mu2)^2 (measured), 9e-8 at 3e-4.
    definite: smallest accepted 9 det M / (tr M * sum of principal 2x2 minors) in
    ``mass_matrix`` (between 1/cond(M) and 9/cond(M)): the smallest eigenvalue
    is then >= 1.1e-13 times the largest, far above the round-off of M's
    entries, so the M returned is positive definite.
    metric: smallest accepted 1 / (tr M tr (A^-1)_qq) of the constrained forward
    dynamics.  Its q-ddot = z_q + Y_q lambda cancels terms ~ |f_q| lambda_max of
    (A^-1)_qq down to ~ |f_q| / lambda_max(M), so it loses ~ eps lambda_max(M)
    lambda_max((A^-1)_qq) (<= 21 eps times it measured), at most 4.6e-7 at 1e-8;
    the product is large when the arms carry almost none of the inertia.

    The accuracy checks (None: left out; single precision sets them, see
    ``emit_c.FLOAT_TOLERANCES``): ik_reach, smallest type-1 measure of ik;
    fk_parallel, smallest type-2 measure of fk; accuracy, per kernel name, the
    smallest accepted product of the measures its round-off grows with
    (mu1 mu2, mu1 mu2^2 or mu1 mu2^2 mu_M); consistency, the largest accepted
    first-order distance of the x handed in from the closure at q,
    |S^-1 Phi| / (2 l_b), relative to mu1 mu2.
    """

    singular: float = 1e-6
    closure: float = 1e-6
    fold: float = 1e-7
    reach: float = 1e-7
    parallel_fk: float = 1e-4
    rank_fold: float = 3e-4
    definite: float = 1e-12
    metric: float = 1e-8
    ik_reach: float | None = None
    fk_parallel: float | None = None
    consistency: float | None = None
    accuracy: tuple[tuple[str, float], ...] = ()

    def bindings(self, kernel: str = "") -> dict[sp.Symbol, float | None]:
        """Values for the symbols of ``TOL`` in kernel ``kernel`` (None: check left out)."""
        return {TOL.singular: self.singular, TOL.closure: self.closure, TOL.fold: self.fold,
                TOL.reach: self.reach, TOL.parallel_fk: self.parallel_fk,
                TOL.rank_fold: self.rank_fold,
                TOL.definite: self.definite, TOL.metric: self.metric,
                TOL.ik_reach: self.ik_reach, TOL.fk_parallel: self.fk_parallel,
                TOL.consistency: self.consistency,
                TOL.accuracy: dict(self.accuracy).get(kernel)}


def active_checks(checks: tuple[Check, ...], bindings: dict[sp.Symbol, float | None]
                  ) -> tuple[Check, ...]:
    """The checks whose tolerance symbols are all bound to a number."""
    off = {s for s, v in bindings.items() if v is None}
    return tuple(c for c in checks
                 if not any(v.free_symbols & off for v in c.values))
