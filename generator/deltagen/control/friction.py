"""Joint friction of the plant and of the controllers' feedforward.

Per joint, on the velocity v of the side the friction acts on (the joint in the
rigid plant, the motor side in the two-mass plant):

    tau_f(v) = f_v v + (f_c + f_s exp(-(v / v_s)^2)) tanh(v / v_eps)      (N m)

viscous f_v (N m s/rad), Coulomb f_c (N m), Stribeck f_s (N m, the breakaway
torque f_c + f_s at rest, decaying over v_s rad/s).  The sign is the smooth
tanh(v / v_eps), not an event-handled discontinuity: the right-hand side stays
Lipschitz, so fixed-step RK4 keeps its order, at the price of a stiff slope
(f_c + f_s) / v_eps through zero velocity (``FrictionConfig.slope``; the plant
refuses an RK4 step that this slope would make unstable) and of creep instead
of true sticking below about v_eps.  It dissipates: v tau_f(v) >= 0 for every v.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ._checks import check_positive


def _non_negative(obj: object, name: str, unit: str) -> None:
    value = getattr(obj, name)
    if not (isinstance(value, (int, float)) and not isinstance(value, bool)
            and math.isfinite(value) and value >= 0.0):
        raise ValueError(f"{type(obj).__name__}.{name} = {value!r} {unit}: must be finite "
                         "and >= 0")


@dataclass(frozen=True)
class FrictionConfig:
    """The same friction on every joint (SI units; all zero: no friction).

    viscous f_v (N m s/rad), coulomb f_c (N m), stribeck f_s (N m),
    stribeck_velocity v_s (rad/s), smoothing v_eps (rad/s) of the sign.
    """

    viscous: float = 0.0
    coulomb: float = 0.0
    stribeck: float = 0.0
    stribeck_velocity: float = 0.05
    smoothing: float = 0.01

    def __post_init__(self) -> None:
        for name, unit in (("viscous", "N m s/rad"), ("coulomb", "N m"), ("stribeck", "N m")):
            _non_negative(self, name, unit)
        check_positive(self, "stribeck_velocity", "smoothing", unit="rad/s")

    @property
    def active(self) -> bool:
        """True when any coefficient is nonzero."""
        return self.viscous > 0.0 or self.coulomb > 0.0 or self.stribeck > 0.0

    @property
    def slope(self) -> float:
        """Largest d tau_f / d v (N m s/rad): f_v + (f_c + f_s) / v_eps at v = 0
        (the Stribeck decay only lowers it)."""
        return self.viscous + (self.coulomb + self.stribeck) / self.smoothing

    def torque(self, v: np.ndarray) -> np.ndarray:
        """tau_f(v) of the module docstring, same shape as v (N m)."""
        v = np.asarray(v, dtype=float)
        level = self.coulomb
        if self.stribeck > 0.0:
            level = level + self.stribeck * np.exp(-(v / self.stribeck_velocity) ** 2)
        return self.viscous * v + level * np.tanh(v / self.smoothing)


@dataclass(frozen=True)
class FrictionFit:
    """Least-squares fit of a run: the rigid-body base parameters of the controller's
    model (``names``, e.g. I_b, m_nt, m_b r_Gb of the lumped model) and f_v, f_c
    (``friction``, with the smoothing the fit assumed); std_error (k + 2,) in the
    same order; condition of the column-scaled regressor; residual RMS (N m)."""

    names: tuple[str, ...]
    base: np.ndarray
    friction: FrictionConfig
    std_error: np.ndarray
    condition: float
    residual_rms: float
    samples: int


#: Above this condition number of the column-scaled regressor the run does not
#: excite the parameters (the threshold of deltagen.identification).
MAX_CONDITION = 1e10


def local_derivatives(q: np.ndarray, h: float, span: int, degree: int = 4) -> tuple:
    """(q, qd, qdd) at samples span .. N - span - 1 of q (N, 3) sampled every h
    seconds, from the least-squares polynomial of ``degree`` through the 2 span + 1
    samples around each (Savitzky-Golay): exact for polynomials up to ``degree``,
    so the bias of a plain central difference, (span h)^2 q^(3) / 6 in qd and
    (span h)^2 q^(4) / 12 in qdd, is gone while the noise is still averaged."""
    j = np.arange(-span, span + 1, dtype=float)
    rows = np.linalg.pinv(np.vander(j, degree + 1, increasing=True))  # (degree+1, 2 span+1)
    n = q.shape[0] - 2 * span
    windows = np.stack([q[i:i + n] for i in range(2 * span + 1)], axis=0)  # (2 span+1, n, 3)
    c = np.einsum("dw,wnj->dnj", rows, windows)
    return c[0], c[1] / h, 2.0 * c[2] / h ** 2


def fit_friction(module, p, t, q, tau, names: tuple[str, ...], smoothing: float = 0.01,
                 span: int = 10, min_speed: float = 0.3) -> FrictionFit:
    """Identify viscous and Coulomb friction with the rigid-body base parameters.

    The model tau = Y(q, qd, qdd) pi + f_v qd + f_c tanh(qd / smoothing) (the
    regressor kernel of an emitted ``module`` with geometry p, extended by the two
    friction columns, the same coefficients on every joint), fitted by least
    squares over the samples k = span .. N - span - 1 of a run: q (N, 3) measured
    joint angles at the uniform times t (N,), tau (N, 3) motor torques.  q, qd and
    qdd from ``local_derivatives`` over +-span samples.  Joint samples slower than
    min_speed (rad/s) are left out: through a reversal the Coulomb torque steps
    within a tick, a jump no local polynomial follows, and the smeared jump biased
    f_v up and f_c down (RL5, 0.8 s cycle: f_v +3 %, f_c -2 % with every sample;
    +0.9 %, -0.2 % without those below 0.3 rad/s).
    Fitting pi jointly keeps an unknown payload from leaking into f_v and f_c.
    """
    t, q, tau = (np.asarray(a, dtype=float) for a in (t, q, tau))
    m = int(span)
    if q.ndim != 2 or q.shape[1] != 3 or tau.shape != q.shape or t.shape != q.shape[:1]:
        raise ValueError(f"t {t.shape}, q {q.shape}, tau {tau.shape}: need (N,), (N, 3), (N, 3)")
    if m < 2 or q.shape[0] < 2 * m + 10:
        raise ValueError(f"span = {span!r} with {q.shape[0]} samples: need span >= 2 and at "
                         "least 2 span + 10 samples")
    qc, qd, qdd = local_derivatives(q, float(np.mean(np.diff(t))), m)
    y = np.asarray(module.regressor(p, qc, qd, qdd), dtype=float)
    cols = np.concatenate([y, np.stack([qd, np.tanh(qd / smoothing)], axis=-1)], axis=-1)
    keep = (np.abs(qd) >= min_speed).reshape(-1)
    if keep.sum() < cols.shape[-1]:
        raise ValueError(f"friction fit: {int(keep.sum())} joint samples at >= {min_speed!r} "
                         f"rad/s, fewer than the {cols.shape[-1]} parameters")
    w, rhs = cols.reshape(-1, cols.shape[-1])[keep], tau[m:-m].reshape(-1)[keep]
    scale = np.linalg.norm(w, axis=0)
    scale[scale == 0.0] = 1.0
    u, s, vt = np.linalg.svd(w / scale, full_matrices=False)
    condition = float(s[0] / s[-1]) if s[-1] > 0 else float("inf")
    if not condition <= MAX_CONDITION:
        raise ValueError(f"friction fit: scaled regressor condition number {condition:.3g} > "
                         f"{MAX_CONDITION:g}: the run does not excite {', '.join(names)}, f_v, f_c")
    est = (vt.T @ ((u.T @ rhs) / s)) / scale
    r = w @ est - rhs
    sigma2 = float(r @ r) / max(rhs.size - est.size, 1)
    cov = (vt.T / s ** 2) @ vt / np.outer(scale, scale) * sigma2
    f_v, f_c = (max(float(v), 0.0) for v in est[-2:])
    return FrictionFit(tuple(names), est[:-2], FrictionConfig(viscous=f_v, coulomb=f_c,
                                                             smoothing=smoothing),
                       np.sqrt(np.diag(cov)), condition, float(np.sqrt(np.mean(r ** 2))),
                       int(qd.shape[0]))
