"""The refusals of the kernels built on the closure terms: x closes the loops, the
type-1 and type-2 singularity measures, the rank of J, and the round-off bounds
of single precision (each a ``program.Check``; error models in docs/accuracy.md
and docs/accuracy-float.md).

Every check is written scaled, with no division: a value >= 0 passes; < 0 or
NaN fails with the check's status.  The closure terms (S, D_i) come from
``kinematics.closure_terms``.
"""

from __future__ import annotations

import sympy as sp

from .kinematics import ClosureTerms
from .program import BAD_INPUT, SINGULAR, TOL, Check, Program
from .symbols import PARAMS


def closure_checks(prog: Program, ct: ClosureTerms, serial: bool, parallel: bool,
                   residual: bool = True, accuracy: int = 0) -> list[Check]:
    """Checks of a kernel that takes (q, x): x closes the loops (BAD_INPUT, skipped
    when x comes from fk), then the type-2 (parallel) and type-1 (serial)
    singularity measures (SINGULAR).  When x comes from fk inside the kernel
    (residual False) the type-2 threshold is tol_parallel_fk: fk's own error
    near the fold is amplified by S^-1 (program.Tolerances).
    Then the accuracy checks (``accuracy_checks``; ``accuracy`` = k > 0 is the power
    of mu2 in the product checked)."""
    p = PARAMS
    checks = []
    tol_parallel = TOL.singular if residual else TOL.parallel_fk
    if residual:
        phi = [prog.define(f"phi{i}", ct.s[i, :].dot(ct.s[i, :]) - p.l_b ** 2) for i in range(3)]
        checks.append(Check("closure", tuple(TOL.closure * p.l_b ** 2 - sp.Abs(r) for r in phi),
                            0.0, BAD_INPUT,
                            "x closes the loops with q: |Phi_i| / l_b^2 <= tol_closure"))
    if parallel:
        name = "tol_singular" if residual else "tol_parallel_fk"
        checks.append(Check("parallel", (sp.Abs(ct.inv_s.det) - tol_parallel * p.l_b ** 3,),
                            0.0, SINGULAR, "away from a type-2 (parallel) singularity: "
                            f"|det[s_1 s_2 s_3]| / l_b^3 >= {name}"))
    if parallel and not residual:
        # x = fk(q) carries ~ eps l_b / mu2 along the fold's normal; where every arm is
        # near type 1 as well (mu_r = |D| / (l_a l_b) small: r_a ~ r_b, l_a ~ l_b, arms
        # level) J-dot q-dot and c move by up to 36 eps / (mu_r mu2)^2 (measured).
        scale = ct.desc.serial_scale * p.l_b ** 3
        checks.append(Check("rank_fold", (sum(d ** 2 for d in ct.d) * ct.inv_s.det ** 2
                                          - (TOL.rank_fold * scale) ** 2,), 0.0, SINGULAR,
                            "not near type 1 on every arm and type 2 at once: sqrt(sum_i "
                            f"|s_i.b_i|^2) / ({ct.desc.serial_scale_text}) |det S| / l_b^3 >= "
                            "tol_rank_fold"))
    if serial:
        checks.append(Check("serial", tuple(sp.Abs(ct.d[i]) - TOL.singular * ct.desc.serial_scale
                                            for i in range(3)),
                            0.0, SINGULAR, "away from a type-1 (serial) singularity: "
                            f"|s_i . b_i| / ({ct.desc.serial_scale_text}) >= tol_singular"))
    if accuracy:
        checks += accuracy_checks(prog, ct, accuracy, sp.Matrix(phi) if residual else None)
    return checks


def rank_check(ct: ClosureTerms) -> Check:
    """J = -S^-1 diag(D) is not close to 0: not every arm at a type-1 singularity (SINGULAR).

    D_i = s_i . b_i carries an absolute round-off ~ eps l_a l_b (the description's
    ``serial_scale``; l_b on a rail), so J (and c, the
    Christoffel C and the plate's share of g, which are J^T times something) carry a
    relative error ~ eps l_a l_b / max_i |D_i|: sum_i D_i^2 >= tol_singular^2 (l_a l_b)^2
    keeps it at ~ 2e-10 (the sum of squares lets a NaN fail the check).  Only the
    configurations with every arm stretched or folded at once fail it, such as the
    plate at the origin of a robot with r_a = r_b and l_a = l_b.
    """
    return Check("rank", (sum(d ** 2 for d in ct.d) - (TOL.singular * ct.desc.serial_scale) ** 2,),
                 0.0, SINGULAR, "J does not vanish (not every arm at a type-1 singularity): "
                 f"sqrt(sum_i |s_i.b_i|^2) / ({ct.desc.serial_scale_text}) >= tol_singular")


def accuracy_checks(prog: Program, ct: ClosureTerms, power: int,
                    phi: sp.Matrix | None) -> list[Check]:
    """The round-off bound of single precision (SINGULAR when it fails).

    Round-off of a kernel grows as eps / (mu1 mu2^k), mu1 = |s_i.b_i| / (l_a l_b) (the
    description's ``serial_scale``, l_b for a rail),
    mu2 = |det S| / l_b^3 (k = 1 for J^-1, 2 for J and what is built on it), so
    the product is checked: |D_i| |det S|^k >= tol_accuracy l_a l_b^(1 + 3k).
    With phi (x handed in), the first-order distance of x from the closure at
    q, e = |S^-1 Phi|_1 / 2 (one Newton step), must also stay below
    tol_consistency l_b mu1 mu2, i.e. l_a l_b^3 |adj(S) Phi|_1 <=
    2 tol_consistency det(S)^2 |D_i|: a stale or rounded x moves J by ~e / (l_b mu1 mu2).
    """
    p = PARAMS
    det = ct.inv_s.det
    det_k = det ** 2 if power == 2 else sp.Abs(det) ** power
    checks = [Check("accuracy", tuple(sp.Abs(ct.d[i]) * det_k - TOL.accuracy
                                      * ct.desc.serial_scale * p.l_b ** (3 * power)
                                      for i in range(3)),
                    0.0, SINGULAR, f"round-off bound: mu1 mu2^{power} >= tol_accuracy")]
    if phi is not None:
        step = ct.inv_s.adj * phi
        dist = prog.define("newton_step_l1", sum(sp.Abs(e) for e in step))
        checks.append(Check("consistency", tuple(
            2 * TOL.consistency * det ** 2 * sp.Abs(ct.d[i])
            - ct.desc.serial_scale * p.l_b ** 2 * dist
            for i in range(3)), 0.0, SINGULAR,
            "x is close enough to the closure at q: |S^-1 Phi|_1 / (2 l_b) <= "
            "tol_consistency mu1 mu2"))
    return checks


def cancellation_check(ct: ClosureTerms, size: sp.Expr, bound: sp.Matrix,
                       what: str) -> Check:
    """The round-off bound of single precision for an output that sums terms which may
    cancel (SINGULAR when it fails).

    Each term carries a relative error up to ~ K eps / (mu1 mu2^2) (``accuracy_checks``),
    so the output carries ~ K eps / (mu1 mu2^2) |bound|_1, bound the componentwise sum
    of the terms' absolute values; relative to ``size`` (the 1-norm the error is
    measured against, <= |bound|_1) it loses a further |bound|_1 / size.  The product
    is checked: mu1 mu2^2 size >= tol_accuracy |bound|_1 (mu1 mu2^2 as in the accuracy
    check, divided by its parameter product, so both sides keep the output's units).
    """
    p = PARAMS
    det = ct.inv_s.det
    parts = sum(bound)
    scale = ct.desc.serial_scale * p.l_b ** 6
    return Check("cancellation", tuple(sp.Abs(ct.d[i]) * det ** 2 / scale * size
                                       - TOL.accuracy * parts for i in range(3)),
                 0.0, SINGULAR, f"{what} is not a cancellation beyond the round-off bound: "
                 "mu1 mu2^2 |y|_1 >= tol_accuracy |terms|_1")
