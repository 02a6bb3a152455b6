"""Margins and bandwidth of the sampled joint loop of Codourey's decoupled PD.

With the mass-matrix decoupling each joint is, to first order, the same loop
(acceleration units: the PD output u is an acceleration, tau = M u):

    plant   P(s) = 1 / (s^2 (T_m s + 1))      (T_m = 0: 1 / s^2), input held over
            each period dt (zero-order hold), output q sampled at the ticks:
            P(z) = C_d (z I - A_d)^-1 B_d with A_d = exp(A dt),
            B_d = int_0^dt exp(A s) ds B (exact discretisation);
    delay   z^-d (``PlantConfig.delay``: the command of tick k applied from k + d);
    PD      C(z) = K_p + K_d (1 - z^-1) / dt, K_p = omega^2, K_d = 2 zeta omega
            (the backward-differenced error of control/controllers.py);

    L(z) = C(z) z^-d P(z),   T(z) = L / (1 + L)  (reference to joint angle).

On z = exp(j w dt), 0 < w <= pi / dt: the gain margin is 1 / |L| where the phase
of L crosses -180 deg (the factor on both gains that puts a closed-loop pole on
the unit circle), the phase margin 180 deg + arg L where |L| crosses 1, the
bandwidth the first w where |T| falls below 1 / sqrt(2).

With a gearbox (``stiffness`` finite) the plant is the two-mass drive of
control/plant.py on one joint, the torque J_t a (J_t = J_m + J_l, the rigid
inertia the decoupling multiplies by; a the lagged acceleration command):

    J_m theta-ddot = J_t a - k (theta - q) - d (theta-dot - q-dot)
    J_l q-ddot     = k (theta - q) + d (theta-dot - q-dot)

and the output theta (encoder on the motor) or q (on the link).  On the robot,
J_l is the arm side's inertia of the excited mode (a row sum of M_l at the
centre of the workspace for a step on every joint).  ``stability_limit``
finds the same gain factor from the closed-loop poles instead (the roots of
z^(1+d) den P + kappa num C num P), a check on the frequency-domain answer.
NumPy only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .robustness import expm

#: Frequency points on (0, pi/dt] for the crossings, log-spaced; crossings are
#: refined by bisection on the exact L.
GRID = 4000


@dataclass(frozen=True)
class JointLoop:
    """The loop: PD omega (rad/s) and zeta, period dt (s), motor lag T_m (s, >= 0),
    delay (control periods, integer >= 0)."""

    omega: float = 40.0
    zeta: float = 1.0
    dt: float = 1e-3
    motor_lag: float = 2e-3
    delay: int = 0
    stiffness: float = float("inf")
    damping: float = 0.0
    j_motor: float = 0.0
    j_link: float = 0.0
    encoder: str = "motor"

    def __post_init__(self) -> None:
        if not self.stiffness > 0.0:
            raise ValueError(f"JointLoop.stiffness = {self.stiffness!r} N m/rad: must be > 0 "
                             "(inf: rigid)")
        if np.isfinite(self.stiffness):
            for name in ("j_motor", "j_link"):
                v = getattr(self, name)
                if not (np.isfinite(v) and v > 0.0):
                    raise ValueError(f"JointLoop.{name} = {v!r} kg m^2: a gearbox needs it "
                                     "finite and > 0")
            if not (np.isfinite(self.damping) and self.damping >= 0.0):
                raise ValueError(f"JointLoop.damping = {self.damping!r} N m s/rad: must be >= 0")
        if self.encoder not in ("motor", "link"):
            raise ValueError(f"JointLoop.encoder = {self.encoder!r}: 'motor' or 'link'")
        for name in ("omega", "zeta", "dt"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0.0):
                raise ValueError(f"JointLoop.{name} = {v!r}: must be finite and > 0")
        if not (np.isfinite(self.motor_lag) and self.motor_lag >= 0.0):
            raise ValueError(f"JointLoop.motor_lag = {self.motor_lag!r} s: must be >= 0")
        if isinstance(self.delay, bool) or int(self.delay) != self.delay or self.delay < 0:
            raise ValueError(f"JointLoop.delay = {self.delay!r}: must be an integer >= 0")

    @property
    def kp(self) -> float:
        return self.omega ** 2

    @property
    def kd(self) -> float:
        return 2.0 * self.zeta * self.omega


def continuous_plant(loop: JointLoop) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of the joint from the acceleration command to the encoder angle:
    state (q, qd) rigid or (q, qd, theta, theta-dot) with a gearbox, then the
    lagged command a when T_m > 0."""
    if np.isfinite(loop.stiffness):
        k, d, jm, jl = loop.stiffness, loop.damping, loop.j_motor, loop.j_link
        a = np.array([[0, 1, 0, 0], [-k / jl, -d / jl, k / jl, d / jl],
                      [0, 0, 0, 1], [k / jm, d / jm, -k / jm, -d / jm]], dtype=float)
        b = np.array([[0.0], [0.0], [0.0], [(jm + jl) / jm]])
        c = np.zeros((1, 4))
        c[0, 2 if loop.encoder == "motor" else 0] = 1.0
    else:
        a, b, c = np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), np.array([[1.0, 0.0]])
    if loop.motor_lag > 0.0:
        n = a.shape[0]
        a = np.block([[a, b], [np.zeros((1, n)), np.array([[-1.0 / loop.motor_lag]])]])
        b = np.vstack([np.zeros((n, 1)), [[1.0 / loop.motor_lag]]])
        c = np.hstack([c, [[0.0]]])
    return a, b, c


def discrete_plant(loop: JointLoop) -> tuple[np.ndarray, np.ndarray]:
    """(num, den) of P(z), highest power first: the zero-order-hold discretisation
    of ``continuous_plant`` (rigid: 1 / (s^2 (T_m s + 1))) at period dt."""
    a, b, c = continuous_plant(loop)
    n = a.shape[0]
    big = np.zeros((n + 1, n + 1))
    big[:n, :n], big[:n, n:] = a * loop.dt, b * loop.dt
    e = expm(big)
    ad, bd = e[:n, :n], e[:n, n:]
    den = np.poly(ad)
    num = np.poly(ad - bd @ c) - den  # C adj(zI - A) B = det(zI - A + B C) - det(zI - A)
    return np.trim_zeros(num, "f"), den


def loop_polynomials(loop: JointLoop) -> tuple[np.ndarray, np.ndarray]:
    """(num, den) of L(z) = C(z) z^-d P(z), highest power first."""
    num_p, den_p = discrete_plant(loop)
    num_c = np.array([loop.kp + loop.kd / loop.dt, -loop.kd / loop.dt])
    den = np.polymul(den_p, np.concatenate([[1.0], np.zeros(1 + loop.delay)]))
    return np.polymul(num_c, num_p), den


def loop_response(loop: JointLoop, w: np.ndarray) -> np.ndarray:
    """L(exp(j w dt)) at the angular frequencies w (rad/s)."""
    num, den = loop_polynomials(loop)
    z = np.exp(1j * np.asarray(w, dtype=float) * loop.dt)
    return np.polyval(num, z) / np.polyval(den, z)


def closed_loop_poles(loop: JointLoop, kappa: float = 1.0) -> np.ndarray:
    """Roots of den L + kappa num L: the closed-loop poles with both gains x kappa."""
    num, den = loop_polynomials(loop)
    return np.roots(np.polyadd(den, kappa * num))


def stability_limit(loop: JointLoop, hi: float = 1e4) -> float:
    """Smallest gain factor kappa > 0 with a closed-loop pole on the unit circle
    (bisection on the spectral radius); inf if none below ``hi``."""
    def radius(k):
        return float(np.max(np.abs(closed_loop_poles(loop, k))))

    if radius(hi) < 1.0:
        return float("inf")
    lo, up = 1e-9, 1.0
    while radius(up) < 1.0:
        lo, up = up, 2.0 * up
    for _ in range(80):
        mid = np.sqrt(lo * up)
        lo, up = (mid, up) if radius(mid) < 1.0 else (lo, mid)
    return float(np.sqrt(lo * up))


@dataclass(frozen=True)
class Margins:
    """gain_margin (factor; inf: none) at phase_crossover (rad/s); phase_margin (deg)
    at gain_crossover (rad/s); bandwidth (rad/s) of T; peak |T| (resonance)."""

    gain_margin: float
    phase_crossover: float
    phase_margin: float
    gain_crossover: float
    bandwidth: float
    peak: float


def _bisect(f, a: float, b: float) -> float:
    fa = f(a)
    for _ in range(60):
        m = 0.5 * (a + b)
        fm = f(m)
        if np.sign(fm) == np.sign(fa):
            a, fa = m, fm
        else:
            b = m
    return 0.5 * (a + b)


def margins(loop: JointLoop) -> Margins:
    """The margins and bandwidth of the module docstring."""
    nyq = np.pi / loop.dt
    w = np.geomspace(1e-3 * loop.omega, nyq, GRID)
    lw = loop_response(loop, w)
    phase = np.unwrap(np.angle(lw))
    # anchor the unwrapped phase: at low frequency L ~ K / s^2 is near -180 deg
    phase -= 2.0 * np.pi * np.round((phase[0] + np.pi) / (2.0 * np.pi))

    def ph(x):  # unwrapped phase at x, continued from the nearest grid point
        i = int(np.clip(np.searchsorted(w, x), 0, GRID - 1))
        d = np.angle(loop_response(loop, np.array([x]))[0]) - phase[i]
        return phase[i] + d - 2.0 * np.pi * np.round(d / (2.0 * np.pi))

    s = phase + np.pi
    cross = np.flatnonzero((s[:-1] > 0) & (s[1:] <= 0))
    if cross.size:
        wpc = _bisect(lambda x: ph(x) + np.pi, w[cross[0]], w[cross[0] + 1])
        gm = 1.0 / abs(loop_response(loop, np.array([wpc]))[0])
    else:
        wpc, gm = float("nan"), float("inf")
    mag = np.abs(lw)
    gc = np.flatnonzero((mag[:-1] > 1) & (mag[1:] <= 1))
    if gc.size:
        wgc = _bisect(lambda x: abs(loop_response(loop, np.array([x]))[0]) - 1.0,
                      w[gc[0]], w[gc[0] + 1])
        pm = float(np.degrees(ph(wgc) + np.pi))
    else:
        wgc, pm = float("nan"), float("nan")
    t = np.abs(lw / (1.0 + lw))
    bw_i = np.flatnonzero((t[:-1] >= np.sqrt(0.5)) & (t[1:] < np.sqrt(0.5)))
    if bw_i.size:
        def tmag(x):
            lx = loop_response(loop, np.array([x]))[0]
            return abs(lx / (1.0 + lx)) - np.sqrt(0.5)
        bw = _bisect(tmag, w[bw_i[0]], w[bw_i[0] + 1])
    else:
        bw = float("nan")
    return Margins(float(gm), float(wpc), pm, float(wgc), float(bw), float(np.max(t)))


def format_margins(loop: JointLoop, m: Margins) -> str:
    """Lines for a human."""
    drive = ""
    if np.isfinite(loop.stiffness):
        w = np.sqrt(loop.stiffness * (1.0 / loop.j_motor + 1.0 / loop.j_link))
        drive = (f"\ntwo-mass drive: k {loop.stiffness:g} N m/rad, d {loop.damping:g} N m s/rad, "
                 f"J_m {loop.j_motor:.4g}, J_l {loop.j_link:.4g} kg m^2 (resonance {w:.4g} "
                 f"rad/s), encoder on the {loop.encoder}")
    return "\n".join([
        f"joint loop: PD omega {loop.omega:g} rad/s, zeta {loop.zeta:g}, dt {1e3 * loop.dt:g} ms, "
        f"motor lag {1e3 * loop.motor_lag:g} ms, delay {loop.delay} tick(s)" + drive,
        f"gain margin {m.gain_margin:.4g} ({20 * np.log10(m.gain_margin):.2f} dB) at "
        f"{m.phase_crossover:.4g} rad/s" + (" (UNSTABLE at these gains)" if m.gain_margin < 1
                                            else ""),
        f"phase margin {m.phase_margin:.2f} deg at {m.gain_crossover:.4g} rad/s",
        f"closed-loop bandwidth (-3 dB) {m.bandwidth:.4g} rad/s ({m.bandwidth / (2 * np.pi):.3g} "
        f"Hz), peak |T| {m.peak:.3f} ({20 * np.log10(m.peak):.2f} dB)",
        f"stability limit from the closed-loop poles: gains x {stability_limit(loop):.4g}"])
