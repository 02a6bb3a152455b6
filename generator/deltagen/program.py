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


# Status codes shared by every backend (conventions "Public C contract").
OK, UNREACHABLE, SINGULAR, BAD_INPUT = 0, 1, 2, 3
STATUS_NAMES = {OK: "DELTA_OK", UNREACHABLE: "DELTA_UNREACHABLE",
                SINGULAR: "DELTA_SINGULAR", BAD_INPUT: "DELTA_BAD_INPUT"}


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

    ``singular`` and ``closure`` bind in every flavour; the others are the
    accuracy checks of single precision (``Tolerances``), and a check that uses
    one of them is left out of a flavour that binds it to None.
    """

    singular: sp.Symbol = sp.Symbol("tol_singular", positive=True)
    closure: sp.Symbol = sp.Symbol("tol_closure", positive=True)
    ik_reach: sp.Symbol = sp.Symbol("tol_ik_reach", positive=True)
    fk_parallel: sp.Symbol = sp.Symbol("tol_fk_parallel", positive=True)
    accuracy: sp.Symbol = sp.Symbol("tol_accuracy", positive=True)
    consistency: sp.Symbol = sp.Symbol("tol_consistency", positive=True)


TOL = ToleranceSymbols()


@dataclass(frozen=True)
class Tolerances:
    """Dimensionless thresholds of the validity checks (independent of units and size).

    singular: smallest accepted normalised singularity measure (type 1:
    |s_i.b_i| / (l_a l_b); type 2: |det[s_1 s_2 s_3]| / l_b^3; mass matrix:
    9 det M / (tr M * sum of its principal 2x2 minors), at least 1/cond(M)).
    closure: largest accepted |Phi_i| / l_b^2 for a plate position handed in with q.

    Why 1e-6 for ``singular``: at a parallel singularity two assemblies merge and
    fk's plate position is only accurate to ~sqrt(eps) = 1.5e-8 (relative), so
    after fk the type-2 measure cannot fall below ~1e-8 even at the exact
    singular q; near the threshold the kernels amplify round-off by ~1/measure^2.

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
    ik_reach: float | None = None
    fk_parallel: float | None = None
    consistency: float | None = None
    accuracy: tuple[tuple[str, float], ...] = ()

    def bindings(self, kernel: str = "") -> dict[sp.Symbol, float | None]:
        """Values for the symbols of ``TOL`` in kernel ``kernel`` (None: check left out)."""
        return {TOL.singular: self.singular, TOL.closure: self.closure,
                TOL.ik_reach: self.ik_reach, TOL.fk_parallel: self.fk_parallel,
                TOL.consistency: self.consistency, TOL.accuracy: dict(self.accuracy).get(kernel)}


def active_checks(checks: tuple[Check, ...], bindings: dict[sp.Symbol, float | None]
                  ) -> tuple[Check, ...]:
    """The checks whose tolerance symbols are all bound to a number."""
    off = {s for s, v in bindings.items() if v is None}
    return tuple(c for c in checks
                 if not any(v.free_symbols & off for v in c.values))
