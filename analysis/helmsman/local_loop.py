"""Crossover, phase margin and helmsman lead from a local polynomial model of G_H at
the crossover (issue 32 items 3-4), with delta-method intervals.

Why not the Welch bins: a Welch estimate averages G_H over the window's main lobe
(several bins of a 216-s segment), and near the crossover, where the loop's phase
changes fastest, that smoothing biased the margin low by up to 8.6 deg and the
crossover by up to 10 % (measured over 3 seas x 2 ships x 2 operator forms x 20 seeds,
tests/measurements/identification_accuracy.py, variant "band").

Here the full record's DFT lines j within +-R of the crossover line are used (R lines
span ``HALF_WIDTH`` of the crossover frequency)
(the closed-loop form of (2.6), delta* = G_H e + remnant, with the disturbance i as
instrument)::

    D_j = (g0 + g1 r + g2 r^2) E_j + (c0 + c1 r) + N_j,   r = (j - j_c) / R

where the second term takes up the leakage of a record that is not periodic (the
local polynomial method of Pintelon and Schoukens) and Z_j = (I_j, r I_j, r^2 I_j,
1, r) are the instruments. The crossing solves |G_H(r) G_G G_S| = 1 on the local
model; margin and lead follow as in analysis.helmsman.loop. The intervals propagate
the instrumental-variable covariance of g through the measures' Jacobian (Student t
on the residual's real degrees of freedom), with the difference from a model one order
richer (cubic G_H, quadratic leakage) added in quadrature: what the polynomials'
approximation may cost, which dominates when the remnant is small.

Two sizes of that interval are formed. The withholding rules below are decided on the
one they were set on: the residual variance over n - p and the whole difference from
the richer model. The interval reported divides the residual by its own length
||I - P||_F^2 = n - 2p + ||P||_F^2 (P = X (Z^H X)^-1 Z^H, the fit's oblique projection,
which a weak instrument makes longer than an orthogonal one, so that n - p overstated
the remnant 1.6-3.7 times in the median). Of the difference d from the richer model it
counts only a difference Hausman's test finds, |d| > 1.96 sqrt(sd3^2 - sd2^2), and of
that only what exceeds the variance the richer model adds, sqrt(d^2 - (sd3^2 - sd2^2)).
With a 1 deg remnant the reported margin interval is 1.5-1.8 seed-to-seed standard
deviations in the median, holding the truth in 97-98 % of trials pooled (2.2-3.9 and
98-99 % over n - p with the whole difference; docs/analysis.md).

Which model is reported. sd3^2 - sd2^2 is the difference's variance only for an
efficient estimator. Both fits are linear in the same D (g = (Z^H X)^-1 Z^H D), so the
difference's exact variance follows from their joint covariance, with the richer model's
residual, which holds only the remnant whichever model is right. Where the margin's
difference exceeds ``MODEL_TEST_CRITICAL`` of that standard deviation, the quadratic
misses something the record shows: the cubic's figures are reported instead
(``g_order`` 3), with its own interval and, in quadrature, its difference from a quartic
G_H with cubic leakage. Without a remnant this is 50-100 % of the trials per case (93 %
in the median), and it removed the quadratic's approximation error (the PID form's
integral term: +0.9 deg on the broadband sea); with a remnant it is 0-11 % (3 % in the
median), which keeps the quadratic's lower variance. The withholding rules stay with the
quadratic.

Identifiability. Where the disturbance hardly excites the loop at the crossover and
the helmsman's remnant drives the helm, any estimator, this one and Welch's alike,
tends to -1/(G_G G_S): a loop of |L| = 1 at every frequency with no margin. Measured
on a narrow swell with 1-2 deg of remnant, the margins came out 26-30 deg low. Such a
loop is flat around the crossing, where the crossover model (ch. 2.3.2; |L| close to
omega_c / omega) falls by a decade per decade; so a crossing whose local |L| falls by
less than ``MIN_LOOP_SLOPE`` decades per decade is reported as not identified. So is
a crossing within R lines of zero frequency, one whose interval leaves the window the
local model describes, and a margin whose interval reaches beyond +-180 deg. Short of
that limit the pull remains: in the standard sea, where it hardly excites D5-5 and E25-10
at the crossover, a 1 deg remnant leaves the margins of all trials, withheld or not, 3 deg
(D5-5, 10 minutes) to 15 deg (E25-10, 20 minutes) low in the median, growing with the
remnant, while the crossover holds (docs/analysis.md, "The bias is the estimator's").
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.stats import t as student_t

from shiphandling.sim.frequency import plant_phase, plant_response
from shiphandling.sim.ship import ShipParams

__all__ = ["LocalLoop", "local_loop", "HALF_WIDTH", "MIN_HALF_WIDTH_LINES",
           "MIN_LOOP_SLOPE", "MODEL_TEST_CRITICAL", "RESOLUTION"]

HALF_WIDTH = 0.45
"""Half-width of the local model's window relative to the crossover frequency: R = 6
DFT lines of a 9-minute record (a 10-minute trial after its run-in) at 0.15 rad/s;
longer records use more lines over the same band, so their intervals shrink instead of
their window, and a slow ship's low crossover gets a window of its own scale."""
MIN_HALF_WIDTH_LINES = 6
"""R is never fewer lines than this (the fit has 5 complex parameters)."""

G_ORDER, LEAKAGE_ORDER = 2, 1
"""Polynomial orders (in r) of G_H and of the leakage term."""

MIN_LOOP_SLOPE = -0.5
"""d log|L| / d log omega at the crossing above which (flatter than half the crossover
model's -1) the loop is not identified (module docstring)."""

MODEL_TEST_CRITICAL = 1.96
"""The reported interval counts the richer model's difference only where it exceeds this
many of its own standard deviations, sqrt(sd3^2 - sd2^2) (Hausman's test at 5 %, per
measure); below that the difference is taken for the richer model's noise, not the
quadratic's error. Without a remnant sd3^2 - sd2^2 is tiny and every difference counts."""

RESOLUTION = (3e-5, 0.002)
"""The narrowest half-widths reported: 3e-5 of the crossover, 0.002 deg of margin and lead.
Without a remnant the cubic's interval can shrink to 1e-5 of the crossover, and there what
neither polynomial describes is as large: the record's transient, which the quadratic
leakage term leaves at 2e-6 of the helm's spectrum, moved noiseless 20-minute McRuer
trials by 6e-6 of the crossover and 0.0006 deg. The floor is five and three times that:
at 1e-5 the crossover intervals of noiseless trials on the heavy sea held the truth in
0.75-1.00 per case; at 3e-5 and 0.002 deg in all of them, as at the 1e-4 and 0.01 deg
used before, which made those intervals 8 seed-to-seed sd wide in the median
(docs/analysis.md)."""

_GRID = np.linspace(-1.0, 1.0, 401)


@dataclass(frozen=True)
class LocalLoop:
    """The local estimate: measures, their [lo, hi] intervals (None when the Jacobian
    loses the crossing), |L|'s log-log slope at the crossing (the quadratic's), the
    window's DFT lines and the residual's real degrees of freedom; ``identified`` False
    with ``reason`` when the measures cannot be trusted; ``g_order`` the order of the G_H
    polynomial whose measures, interval and dof these are (module docstring)."""

    crossover_rad_s: float
    phase_margin_deg: float
    helmsman_lead_deg: float
    crossover_ci_rad_s: tuple | None
    phase_margin_ci_deg: tuple | None
    helmsman_lead_ci_deg: tuple | None
    loop_slope: float
    lines: int
    dof: int
    identified: bool
    reason: str = ""
    g_order: int = G_ORDER

    def to_dict(self) -> dict:
        return asdict(self)


def _record_lines(i, e, d, dt: float, omega: float) -> tuple[int, float, int]:
    """(samples n, DFT line spacing dw in rad/s, half-width R in lines) of the local
    model of a record around ``omega``: R spans ``HALF_WIDTH`` of ``omega``, at least
    ``MIN_HALF_WIDTH_LINES``."""
    n = min(len(i), len(e), len(d))
    dw = 2 * np.pi / (max(n, 1) * dt)
    return n, dw, max(MIN_HALF_WIDTH_LINES, int(round(HALF_WIDTH * omega / dw)))


def _record_spectra(i, e, d, n: int):
    """The DFTs (I, E, D) of the first ``n`` samples of each signal, mean removed."""
    return tuple(np.fft.rfft(np.asarray(x[:n], float) - np.mean(x[:n])) for x in (i, e, d))


def _window(kc: int, n_lines: int, R: int) -> tuple[int, int, int]:
    kc = min(max(kc, R + 1), n_lines - R - 1)
    return kc, kc - R, kc + R + 1


def _design(I, E, kc, R, order=G_ORDER, leakage=LEAKAGE_ORDER):
    """(kc, lo, hi, X, Z, T) of the local model on lines lo..hi-1 around ``kc`` (moved
    in from the record's ends): regressors X = (E r^k, leakage terms), instruments
    Z = (I r^k, leakage terms) and the leakage terms T (module docstring)."""
    kc, lo, hi = _window(kc, I.size, R)
    r = (np.arange(lo, hi) - kc) / R
    P = np.vander(r, order + 1, increasing=True)
    T = np.vander(r, leakage + 1, increasing=True)
    return kc, lo, hi, np.hstack([E[lo:hi, None] * P, T]), np.hstack([I[lo:hi, None] * P, T]), T


def _iv_fit(I, E, D, kc, R, order=G_ORDER, leakage=LEAKAGE_ORDER):
    """(kc, g, covariance of g, real dof, residual-length factor) of the local IV model
    (module docstring). The covariance divides the residual by its n - p degrees of
    freedom (what the withholding rules were set on); the factor (n - p) / ||I - P||_F^2,
    with P = X (Z^H X)^-1 Z^H the fit's oblique projection, turns it into the division by
    the residual's own length n - 2p + ||P||_F^2 that the reported interval uses."""
    kc, lo, hi, X, Z, _ = _design(I, E, kc, R, order, leakage)
    if np.linalg.matrix_rank(Z) < Z.shape[1]:
        raise np.linalg.LinAlgError("the instruments are degenerate over the window")
    A = Z.conj().T @ X
    g = np.linalg.solve(A, Z.conj().T @ D[lo:hi])
    eta = D[lo:hi] - X @ g
    dof = (hi - lo) - X.shape[1]
    s2 = float(np.sum(np.abs(eta) ** 2)) / dof
    Ai = np.linalg.inv(A)
    C = s2 * Ai @ (Z.conj().T @ Z) @ Ai.conj().T
    projection = X @ Ai @ Z.conj().T
    residual_length = (hi - lo) - 2 * X.shape[1] + float(np.sum(np.abs(projection) ** 2))
    k = order + 1
    return kc, g[:k], C[:k, :k], 2 * dof, dof / residual_length


def _measures(g, kc, R, dw, ship, lead_ref):
    """(r0, omega_c, margin deg, lead deg, slope) of the crossing nearest the window's
    centre, or None when the local |L| does not cross 1 downwards."""
    w = dw * (kc + _GRID * R)
    G = np.polyval(g[::-1], _GRID)
    lm = np.log(np.abs(G * plant_response(ship, w)))
    idx = np.flatnonzero((lm[:-1] >= 0) & (lm[1:] < 0))
    if idx.size == 0:
        return None
    k = int(idx[np.argmin(np.abs(_GRID[idx]))])
    f = lm[k] / (lm[k] - lm[k + 1])
    r0 = _GRID[k] + f * (_GRID[k + 1] - _GRID[k])
    wc = dw * (kc + r0 * R)
    lead = float(np.angle(np.polyval(g[::-1], r0)))
    lead += 2 * np.pi * np.round((lead_ref - lead) / (2 * np.pi))
    margin = 180 + np.degrees(lead + float(plant_phase(ship, wc)))
    if w[k] > 0:
        slope = (lm[k + 1] - lm[k]) / (np.log(w[k + 1]) - np.log(w[k]))
    else:            # a window reaching 0 rad/s: the crossing near zero is refused anyway
        slope = float("nan")
    return r0, wc, margin, np.degrees(lead), slope


def _real_covariance(C: np.ndarray) -> np.ndarray:
    """Covariance of (Re g0, Im g0, Re g1, ...) from the complex covariance of a
    circular estimate."""
    n = C.shape[0]
    S = np.zeros((2 * n, 2 * n))
    S[0::2, 0::2] = S[1::2, 1::2] = C.real / 2
    S[0::2, 1::2] = -C.imag / 2
    S[1::2, 0::2] = C.imag / 2
    return S


def _jacobian(g, kc, R, dw, ship, base):
    """d(omega_c, margin, lead, slope) / d(Re g0, Im g0, Re g1, ...) by forward
    differences, or None when a perturbed model loses the crossing."""
    h = 1e-6 * max(float(np.abs(g).max()), 1e-12)
    J = np.zeros((base.size, 2 * g.size))
    for p in range(2 * g.size):
        gp = g.copy()
        gp[p // 2] += h if p % 2 == 0 else 1j * h
        mp = _measures(gp, kc, R, dw, ship, np.radians(base[2]))
        if mp is None:
            return None
        J[:, p] = (np.array(mp[1:]) - base) / h
    return J


def _delta_sd(J, C) -> np.ndarray:
    """Delta-method standard errors of (omega_c, margin, lead, slope) from their
    Jacobian and the complex covariance of g."""
    return np.sqrt(np.maximum(np.diag(J @ _real_covariance(C) @ J.T), 0.0))


def _estimate_map(I, E, kc, R, order, leakage) -> np.ndarray:
    """The rows of (Z^H X)^-1 Z^H that turn the window's D into G_H's coefficients: each
    fit is linear in the same D, so two fits' joint covariance is s2 M_a M_b^H."""
    _, _, _, X, Z, _ = _design(I, E, kc, R, order, leakage)
    return np.linalg.solve(Z.conj().T @ X, Z.conj().T)[:order + 1]


def local_loop(i, e, d, dt: float, ship: ShipParams, omega_start: float,
               lead_start_deg: float, confidence: float = 0.95) -> LocalLoop | None:
    """The local estimate around ``omega_start`` (the Welch crossover), the window
    re-centred on the crossing up to four times; None when the record is too short
    for the window, the local model never crosses |L| = 1, or its window is singular
    (no disturbance there to identify it by)."""
    if not np.isfinite(omega_start) or omega_start <= 0:
        return None
    n, dw, R = _record_lines(i, e, d, dt, omega_start)
    if n // 2 < 2 * R + 3:
        return None
    I, E, D = _record_spectra(i, e, d, n)
    kc = int(round(omega_start / dw))
    lead_ref = np.radians(lead_start_deg if np.isfinite(lead_start_deg) else 0.0)
    try:
        centre = kc
        for _ in range(4):      # kc stays the centre g was fitted on, also when the
            kc, g, C, dof, shrink = _iv_fit(I, E, D, centre, R)   # fourth fit ends off it
            m = _measures(g, kc, R, dw, ship, lead_ref)
            if m is None:
                return None
            if abs(m[0]) <= 0.5:
                break
            centre = int(round(m[1] / dw))
        base = np.array(m[1:])
        wc, margin, lead, slope = (float(v) for v in base)
        J = _jacobian(g, kc, R, dw, ship, base)
        sd = None if J is None else _delta_sd(J, C)
        check = _richer_model(I, E, D, kc, R, dw, ship, base, J,
                              None if sd is None else sd * np.sqrt(shrink))
    except np.linalg.LinAlgError:    # a singular window: the disturbance does not excite it
        return None
    reason, cubic = "", None
    if sd is None or check is None:
        reason = "a model within the estimate's uncertainty loses the crossing"
        ci = reported = [None, None, None]
    else:
        difference, allowance, cubic = check
        q = float(student_t.ppf(0.5 + confidence / 2, dof))
        ci = _intervals(base, np.hypot(q * sd, difference))
        reported = _intervals(base, np.hypot(q * sd * np.sqrt(shrink), allowance))
        if slope > MIN_LOOP_SLOPE:
            reason = (f"the measured |L| falls by only {-slope:.2f} decades per decade at the "
                      f"crossing (under {-MIN_LOOP_SLOPE:g}; the crossover model's is 1): the "
                      "helm there follows the helmsman's own remnant more than the "
                      "disturbance, and such a loop reads as |L| = 1 with no margin "
                      "whatever the helmsman")
        elif wc < dw * (R + 1):
            reason = (f"the crossing ({wc:.3f} rad/s) lies within the local model's "
                      f"{R} lines of zero frequency, where a local model of this record "
                      "does not hold")
        elif max(abs(ci[1][0]), abs(ci[1][1])) > 180:
            reason = (f"the margin's interval ({ci[1][0]:.0f} to {ci[1][1]:.0f} deg) reaches "
                      "beyond +-180 deg and bounds nothing")
        elif ci[0][0] < dw * (kc - R) or ci[0][1] > dw * (kc + R):
            reason = (f"the crossover's interval ({ci[0][0]:.3f}-{ci[0][1]:.3f} rad/s) reaches "
                      f"beyond the {dw * (kc - R):.3f}-{dw * (kc + R):.3f} rad/s the local "
                      "model describes")
    order = G_ORDER
    if reason:                       # the intervals the reason was decided on
        reported = ci
    elif cubic is not None:          # the richer model's point, its own interval
        base3, sd3, dof, allowance3 = cubic
        q3 = float(student_t.ppf(0.5 + confidence / 2, dof))
        wc, margin, lead = (float(v) for v in base3[:3])
        reported, order = _intervals(base3, np.hypot(q3 * sd3, allowance3)), G_ORDER + 1
    return LocalLoop(wc, margin, lead, *reported, slope, 2 * R + 1, int(dof), not reason, reason,
                     order)


def _intervals(base, half) -> list[tuple[float, float]]:
    """[lo, hi] of crossover, margin and lead from their half-widths, at least
    ``RESOLUTION``."""
    floor = (RESOLUTION[0] * abs(base[0]), RESOLUTION[1], RESOLUTION[1])
    return [(float(b - max(w, f)), float(b + max(w, f)))
            for b, w, f in zip(base[:3], half[:3], floor)]


def _richer_model(I, E, D, kc, R, dw, ship, base, J, sd2):
    """The quadratic's fit against the model one order richer (cubic G_H, quadratic
    leakage), the approximation's check (module docstring): None when the richer model
    loses the crossing, else (|d|, the allowance, cubic) with d the measures' difference.
    |d| is the allowance the withholding rules use. The reported interval's allowance is,
    per measure, 0 where Hausman's test does not find d (|d| <= MODEL_TEST_CRITICAL
    sqrt(sd3^2 - sd2^2)) and sqrt(d^2 - (sd3^2 - sd2^2)) where it does, with both
    standard errors on the residual's own length; |d| where the richer model's errors
    cannot be had. J is the quadratic's Jacobian, sd2 its standard errors on the
    residual's own length (None with J). ``cubic`` is None unless the margin's d exceeds MODEL_TEST_CRITICAL of
    its exact standard deviation with the richer model's residual; then it is (its
    measures, their standard errors, its real dof, the allowance from the model one
    order richer still), which ``local_loop`` reports instead."""
    _, g3, C3, dof3, shrink3 = _iv_fit(I, E, D, kc, R, order=G_ORDER + 1,
                                       leakage=LEAKAGE_ORDER + 1)
    m3 = _measures(g3, kc, R, dw, ship, np.radians(base[2]))
    if m3 is None:
        return None
    base3 = np.array(m3[1:])
    diff = base3 - base
    J3 = _jacobian(g3, kc, R, dw, ship, base3)
    if J is None or J3 is None:
        return np.abs(diff), np.abs(diff), None
    sd3 = _delta_sd(J3, C3 * shrink3)
    added = np.maximum(sd3 ** 2 - sd2 ** 2, 0.0)
    found = diff ** 2 > MODEL_TEST_CRITICAL ** 2 * added
    allowance = np.where(found, np.sqrt(np.maximum(diff ** 2 - added, 0.0)), 0.0)
    if diff[1] ** 2 <= MODEL_TEST_CRITICAL ** 2 * _difference_variance(
            I, E, kc, R, J, J3, C3[0, 0].real * shrink3)[1]:
        return np.abs(diff), allowance, None
    return np.abs(diff), allowance, (base3, sd3, dof3,
                                     _next_order_difference(I, E, D, kc, R, dw, ship, base3,
                                                            np.abs(diff)))


def _difference_variance(I, E, kc, R, J2, J3, c00_3) -> np.ndarray:
    """The variance of the richer model's measures less the quadratic's, both linear in
    the same D: joint covariance s2 M M^H with M the two fits' maps (_estimate_map) and
    s2 the richer model's residual variance (c00_3 is its g0 variance)."""
    M3 = _estimate_map(I, E, kc, R, G_ORDER + 1, LEAKAGE_ORDER + 1)
    M = np.vstack([_estimate_map(I, E, kc, R, G_ORDER, LEAKAGE_ORDER), M3])
    s2 = c00_3 / float(np.sum(np.abs(M3[0]) ** 2))
    Jd = np.hstack([-J2, J3])
    return np.maximum(np.diag(Jd @ _real_covariance(s2 * (M @ M.conj().T)) @ Jd.T), 0.0)


def _next_order_difference(I, E, D, kc, R, dw, ship, base3, fallback) -> np.ndarray:
    """|measures of a quartic G_H with cubic leakage - the cubic's|, the cubic's
    allowance; ``fallback`` where that model is singular or loses the crossing."""
    try:
        _, g4, _, _, _ = _iv_fit(I, E, D, kc, R, order=G_ORDER + 2, leakage=LEAKAGE_ORDER + 2)
    except np.linalg.LinAlgError:
        return fallback
    m4 = _measures(g4, kc, R, dw, ship, np.radians(base3[2]))
    return fallback if m4 is None else np.abs(np.array(m4[1:]) - base3)
