"""Weather-adjust nonlinearities: describing functions, Kochenburger self-excited
oscillation, steering reduction and the nonlinear power loss (Hasegawa 1982, ch. 5).

Describing functions N(X) for a sinusoid of amplitude X into an element of width a
(x = X / a) (Fig. 5.4):

- dead band: N = 1 - (2/pi) (asin(1/x) + (1/x) sqrt(1 - 1/x^2)) for x > 1, else 0;
- dual gain (gain n inside |x| <= a, 1 outside): N = n + (1 - n) (1 - (2/pi) (asin(1/x)
  - (1/x) sqrt(1 - 1/x^2))) for x > 1, else n;
- backlash (play 2a): Re N = (1/pi) (pi/2 + asin(1 - 2/x) + (1 - 2/x) sqrt(1 - (1 - 2/x)^2)),
  Im N = -(4/pi) (1/x) (1 - 1/x), for x > 1 (a phase lag).

Approximate dual-input DF (Figs. 5.6, 5.8): with a fast sinusoid B sin(beta t) on top
of a slow input A0, the element's mean output is the altered nonlinearity
A_v(A0, B) = (1/2 pi) integral f(A0 + B sin th) d th (5.3)-(5.4); its describing
function (computed numerically) replaces N(X) for the slow oscillation. For Gaussian
high-frequency noise of standard deviation sigma the average is over the normal
distribution (the seed's sqrt(2) sigma / a parameter).

Kochenburger (5.1)-(5.2): 1 + N(X) G(j w) = 0 with G = Kp (1 + j w TD) G_G G_S. For a
real N: G(j w0) is real and negative, N(x0) = -1 / G(j w0); for backlash the complex
equation is solved numerically.

Steering reduction by the element for a wave-induced rudder of amplitude delta0*
(5.10)-(5.12), and the power losses (5.24), (5.25), (5.26), J_NL = J_0 + J_N (5.27).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from shiphandling.sim.frequency import plant_phase, plant_response
from shiphandling.sim.ship import ShipParams
from shiphandling.sim.units import DEG

__all__ = ["df_deadband", "df_dualgain", "df_backlash", "describing_function_of",
           "numeric_df", "altered_nonlinearity", "dual_input_df", "Oscillation",
           "kochenburger", "oscillation_grid", "steering_reduction", "backlash_reduction_seed",
           "oscillation_loss", "reduced_loss"]


def df_deadband(x) -> np.ndarray:
    x = np.asarray(x, float)
    r = np.where(x > 1, 1 / np.maximum(x, 1), 1.0)
    return np.where(x > 1, 1 - 2 / np.pi * (np.arcsin(r) + r * np.sqrt(1 - r**2)), 0.0)


def df_dualgain(x, n: float = 0.1) -> np.ndarray:
    x = np.asarray(x, float)
    r = np.where(x > 1, 1 / np.maximum(x, 1), 1.0)
    outside = 1 - 2 / np.pi * (np.arcsin(r) - r * np.sqrt(1 - r**2))
    return np.where(x > 1, n + (1 - n) * outside, n)


def df_backlash(x) -> np.ndarray:
    """Complex N of a backlash with play 2a at amplitude ratio x = X/a (0 for x <= 1)."""
    x = np.asarray(x, float)
    xs = np.maximum(x, 1.0)
    u = 1 - 2 / xs
    re = (np.pi / 2 + np.arcsin(u) + u * np.sqrt(np.maximum(1 - u**2, 0))) / np.pi
    im = -4 / np.pi / xs * (1 - 1 / xs)
    return np.where(x > 1, re + 1j * im, 0.0)


def describing_function_of(kind: str, x, n: float = 0.1):
    if kind == "deadband":
        return df_deadband(x)
    if kind == "dualgain":
        return df_dualgain(x, n)
    if kind == "backlash":
        return df_backlash(x)
    raise ValueError(f"unknown weather adjust {kind!r}")


def numeric_df(element, X: float, n_cycles: int = 4, n: int = 4000) -> complex:
    """Harmonic balance of a simulated sinusoid: first Fourier coefficient of the
    element's output over the last cycle divided by the input amplitude."""
    element.reset()
    th = np.linspace(0, 2 * np.pi * n_cycles, n * n_cycles, endpoint=False)
    y = np.array([element(X * math.sin(t)) for t in th])
    last = slice(-n, None)
    b1 = 2 * np.mean(y[last] * np.sin(th[last]))
    a1 = 2 * np.mean(y[last] * np.cos(th[last]))
    return complex(b1, a1) / X


def altered_nonlinearity(f, A0, B: float, gaussian: bool = False, n: int = 721):
    """Mean output for slow input A0 under a fast sinusoid of amplitude B (5.3)-(5.4),
    or fast Gaussian noise of standard deviation B."""
    A0 = np.asarray(A0, float)
    if gaussian:
        z, w = np.polynomial.hermite_e.hermegauss(61)
        w = w / w.sum()
        return np.sum(w * f(A0[..., None] + B * z), axis=-1)
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.mean(f(A0[..., None] + B * np.sin(th)), axis=-1)


def dual_input_df(f, x, y: float, a: float = 1.0, gaussian: bool = False, n: int = 721):
    """Approximate dual-input DF: the DF of the altered nonlinearity for slow amplitude
    x a, fast amplitude y a (sinusoid) or sqrt(2) sigma / a = y (Gaussian)."""
    B = y * a / math.sqrt(2) if gaussian else y * a
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    out = []
    for X in np.atleast_1d(np.asarray(x, float)) * a:
        g = altered_nonlinearity(f, X * np.sin(th), B, gaussian)
        out.append(2 * np.mean(g * np.sin(th)) / X)
    return np.array(out)


@dataclass(frozen=True)
class Oscillation:
    """Self-excited oscillation: amplitude ratio x0 = X0 / a of the element's input,
    frequency omega0 (rad/s), the element's N(x0); ``exists`` False when none."""

    kind: str
    a_deg: float
    Kp: float
    TD: float
    exists: bool
    x0: float
    omega0: float
    N0: complex

    def to_dict(self) -> dict:
        d = asdict(self)
        d["N0"] = [self.N0.real, self.N0.imag]
        return d


def _loop(Kp, TD, ship, w):
    return Kp * (1 + 1j * w * TD) * plant_response(ship, w)


def _invert_real_df(kind: str, target: np.ndarray, n: float) -> np.ndarray:
    """x with N(x) = target on the decreasing-gain branch (x from 1 to 1e4)."""
    xs = np.geomspace(1.0 + 1e-9, 1e4, 4000)
    N = describing_function_of(kind, xs, n).real        # increasing in x
    return np.interp(target, N, xs, left=np.nan, right=np.nan)


def oscillation_grid(kind: str, Kp, TD, ship: ShipParams, a: float, n: float = 0.1,
                     omega=None) -> dict:
    """Kochenburger oscillation for real DFs (dead band, dual gain), vectorised over a
    (Kp, TD) grid: omega0 at the lowest frequency where the loop's phase crosses -180
    deg with |G| > 1 (the crossing that gives a stable limit cycle for an unstable
    ship, Fig. 5.2 (II)), x0 from N(x0) = 1 / |G(j omega0)|."""
    if kind == "backlash":
        raise ValueError("backlash has a complex DF: use kochenburger() per point")
    w = np.geomspace(1e-3, 5, 600) if omega is None else np.asarray(omega)
    Kp, TD = np.broadcast_arrays(np.asarray(Kp, float), np.asarray(TD, float))
    ph = np.arctan(w * TD[..., None]) + plant_phase(ship, w) + np.pi     # phase + 180
    mag = Kp[..., None] * np.abs(1 + 1j * w * TD[..., None]) * np.abs(plant_response(ship, w))
    cross = (ph[..., :-1] < 0) & (ph[..., 1:] >= 0) & (mag[..., :-1] > 1)
    has = cross.any(axis=-1)
    k = np.argmax(cross, axis=-1)
    take = lambda arr, i: np.take_along_axis(arr, i[..., None], axis=-1)[..., 0]  # noqa: E731
    # refine the bracketed crossing by a few secant steps on the exact phase
    lw = np.log(w)
    lo, hi = lw[k], lw[k + 1]
    p_lo, p_hi = take(ph, k), take(ph, k + 1)
    tdk = TD

    def phase_at(lwx):
        wx = np.exp(lwx)
        return np.arctan(wx * tdk) + plant_phase(ship, wx) + np.pi

    for _ in range(4):
        with np.errstate(all="ignore"):
            mid = lo - p_lo * (hi - lo) / np.where(p_hi != p_lo, p_hi - p_lo, 1.0)
        mid = np.clip(np.nan_to_num(mid, nan=lw[0]), np.minimum(lo, hi), np.maximum(lo, hi))
        pm = phase_at(mid)
        left = pm < 0
        lo, p_lo = np.where(left, mid, lo), np.where(left, pm, p_lo)
        hi, p_hi = np.where(left, hi, mid), np.where(left, p_hi, pm)
    with np.errstate(all="ignore"):
        w0 = np.exp(np.clip(lo - p_lo * (hi - lo) / np.where(p_hi != p_lo, p_hi - p_lo, 1.0),
                            lw[0], lw[-1]))
    g0 = Kp * np.abs(1 + 1j * w0 * TD) * np.abs(plant_response(ship, w0))
    target = 1 / g0
    x0 = _invert_real_df(kind, target, n)
    ok = has & np.isfinite(x0)
    return {"exists": ok, "x0": np.where(ok, x0, np.nan), "omega0": np.where(ok, w0, np.nan),
            "N0": np.where(ok, target, np.nan)}


def kochenburger(kind: str, Kp: float, TD: float, ship: ShipParams, a: float,
                 n: float = 0.1) -> Oscillation:
    """Oscillation of one (Kp, TD); backlash by a numerical solution of
    N(x) G(j w) = -1 (scipy.optimize.fsolve from the dead-band point)."""
    if kind != "backlash":
        g = oscillation_grid(kind, np.array(Kp), np.array(TD), ship, a, n)
        return Oscillation(kind, a / DEG, Kp, TD, bool(g["exists"]), float(g["x0"]),
                           float(g["omega0"]), complex(float(g["N0"])))
    from scipy.optimize import fsolve

    start = oscillation_grid("deadband", np.array(Kp), np.array(TD), ship, a)
    if not bool(start["exists"]):
        w_try = np.geomspace(1e-3, 1, 60)
    else:
        w_try = [float(start["omega0"])]

    def eq(v):
        lx, lw = np.clip(v, [-30.0, -12.0], [12.0, 3.0])
        r = df_backlash(math.exp(lx) + 1.0) * _loop(Kp, TD, ship, math.exp(lw)) + 1
        return [float(r.real), float(r.imag)]

    for w_guess in w_try:
        for x_guess in (2.0, 5.0, 20.0, 100.0):
            sol, info, ier, _ = fsolve(eq, [math.log(x_guess), math.log(w_guess)], full_output=True)
            if ier == 1 and np.max(np.abs(eq(sol))) < 1e-9 and sol[0] < 12 and -12 < sol[1] < 3:
                x0, w0 = math.exp(sol[0]) + 1.0, math.exp(sol[1])
                return Oscillation(kind, a / DEG, Kp, TD, True, x0, w0, complex(df_backlash(x0)))
    return Oscillation(kind, a / DEG, Kp, TD, False, math.nan, math.nan, complex(math.nan))


def steering_reduction(kind: str, r, n: float = 0.1) -> np.ndarray:
    """delta_NL^2 / delta_L^2 for a sinusoidal command of amplitude delta0* through the
    element, r = a / delta0*: dead band (5.10), dual gain (5.12), backlash (derived here,
    see :func:`backlash_reduction_seed` for the seed's printed (5.11), which a simulated
    sinusoid does not reproduce)."""
    r = np.asarray(r, float)
    if kind == "deadband":
        rr = np.minimum(r, 1.0)
        v = (1 + 2 * rr**2) * (1 - 2 / np.pi * np.arcsin(rr)) - 6 / np.pi * rr * np.sqrt(1 - rr**2)
        return np.where(r >= 1, 0.0, v)
    if kind == "dualgain":
        rr = np.minimum(r, 1.0)
        v = 1 - 2 / np.pi * (1 - n**2) * (np.arcsin(rr) - rr * np.sqrt(1 - rr**2))
        return np.where(r >= 1, n**2, v)
    if kind == "backlash":
        # half-width a: the output holds 1 - r from the peak until the input is back at
        # 1 - 2r (theta2 = pi - asin(1 - 2r)), then follows sin(theta) + r to the trough
        rr = np.minimum(r, 1.0)
        t2 = np.pi - np.arcsin(1 - 2 * rr)
        s2, c2 = 1 - 2 * rr, -2 * np.sqrt(np.maximum(rr - rr**2, 0))
        I = ((1 - rr) ** 2 * (t2 - np.pi / 2) + 3 * np.pi / 4 - t2 / 2 + s2 * c2 / 2
             + 2 * rr * c2 + rr**2 * (1.5 * np.pi - t2)) / np.pi
        return np.where(r >= 1, 0.0, 2 * I)
    raise ValueError(f"unknown weather adjust {kind!r}")


def backlash_reduction_seed(r) -> np.ndarray:
    """The seed's (5.11) as printed (kept for comparison; see steering_reduction)."""
    rr = np.minimum(np.asarray(r, float), 0.5)
    return (1 + 8 * rr**2 + (1 - 8 * rr) / np.pi * np.arccos(1 - 2 * rr)
            - 2 / np.pi * (1 + 6 * rr) * np.sqrt(rr - rr**2))


def oscillation_loss(osc_x0, osc_w0, N0, Kp, TD, a: float, ship: ShipParams, weights) -> np.ndarray:
    """J_0 (%) of the self-excited oscillation (5.24); a in rad; 0 where there is none."""
    amp = np.asarray(osc_x0) * a                               # rad, input amplitude
    w0 = np.asarray(osc_w0)
    LV = ship.L_over_V
    J = ((weights.l1 + weights.l3 * w0**2 * LV**2) / (np.asarray(Kp) ** 2 * (1 + (np.asarray(TD) * w0) ** 2))
         + weights.l2 * np.abs(N0) ** 2) * amp**2 / 2
    return np.where(np.isfinite(J), J, 0.0)


def reduced_loss(kind: str, a: float, psi2, delta2, r2, delta2_wave, omega_wave: float,
                 ship: ShipParams, weights, n: float = 0.1, whole: bool = False):
    """J_N with the weather adjust's steering reduction: (5.26) (only delta^2 reduced) or
    (5.25) (``whole``: J_L times the ratio). delta0* from the wave part of the linear
    rudder, delta0* = sqrt(1 + TE^2 w_w^2) sqrt(2 delta_L,wave^2) (5.6)-(5.7)."""
    d0 = np.sqrt(1 + (ship.TE_eff * omega_wave) ** 2) * np.sqrt(2 * np.asarray(delta2_wave))
    with np.errstate(divide="ignore"):
        ratio = steering_reduction(kind, np.where(d0 > 0, a / d0, np.inf), n)
    if whole:
        return ratio * (weights.l1 * psi2 + weights.l2 * delta2 + weights.l3 * r2)
    return weights.l1 * psi2 + weights.l2 * (delta2 - delta2_wave + ratio * delta2_wave) + weights.l3 * r2
