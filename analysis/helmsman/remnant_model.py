"""The remnant of a fitted operator, from the closed-loop residual (Fig. 2.7).

The helmsman is a linear part G_H plus a remnant n: delta* = G_H e + n. With the McRuer
fit standing for G_H (analysis.helmsman.operator_fit), the residual
n_hat = delta* - G_fit e, the fitted operator run on the recorded heading error, is the
remnant (plus what the fit misses). In closed loop the remnant also moves e, so the
incoherent part of delta* (the describing function's ``remnant_psd``) is the remnant
through the loop's sensitivity, not the remnant; the residual is the remnant itself.

Its model is the virtual helmsmen's (sim.controllers, sim.human_operators): first-order
filtered white noise of stationary rms ``rms_rad`` and corner ``omega_radps``, the
discrete n_k+1 = a n_k + b w_k with a = exp(-omega dt), b = rms sqrt(1 - a^2), whose
one-sided spectrum is S(f) = 2 dt b^2 / |1 - a exp(-j 2 pi f dt)|^2. Both are fitted to
the log of the residual's Welch spectrum (scipy.signal.welch) from ``FIT_FROM_RADPS`` up to
the Nyquist frequency. Below that the residual also holds what the fit misses where the
heading error has its power: on the default study's virtual participants a fit whose
low-frequency gain is 17 % high put 3.1 deg of rms into the residual of a 0.85 deg
remnant; the spectrum above 0.5 rad/s gave 0.82 deg. The model carries the remnant's
level down to zero frequency. Where the heading error itself has power above 0.5 rad/s
(a narrow swell near 0.6 rad/s) a poor fit leaks into that band too: there the estimate
read 0.6-1.7 deg for remnants of 0.49-0.72 deg, with corners of 0.4-0.7 rad/s for 2.
Keeping only the frequencies where the fit's own output is below the residual did not
help (the corner is then undetermined).

``vaf`` is the share of the helm command's variance the fitted operator accounts for
open loop on the recorded error, 1 - var(n_hat) / var(delta*) (the variance accounted
for of the manual-control literature).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.signal import bilinear, lfilter, welch

from .operator_fit import McRuerFit

__all__ = ["RemnantEstimate", "fitted_operator_output", "remnant_estimate", "vaf"]

FIT_FROM_RADPS = 0.5
"""rad/s: the remnant's spectrum is fitted from here up (module docstring)."""
CORNER_RANGE = (0.05, 30.0)
"""rad/s: bounds of the fitted corner."""
SEGMENT_S = 100.0
"""s: Welch segment of the residual's spectrum (0.06 rad/s resolution)."""


@dataclass(frozen=True)
class RemnantEstimate:
    rms_rad: float
    omega_radps: float
    vaf: float

    def to_dict(self) -> dict:
        return {"rms_deg": math.degrees(self.rms_rad), "omega_radps": self.omega_radps,
                "vaf": self.vaf}


def fitted_operator_output(fit: McRuerFit, e: np.ndarray, dt: float) -> np.ndarray:
    """The fitted operator Kp (1 + TL s) / ((1 + TI s)(1 + TN s)) e^(-tau s) on the
    sequence ``e`` (rad), discretised by Tustin's rule (as the virtual helmsmen are)
    with the delay in whole steps, from rest (a model without lags as
    :meth:`McRuerFit.simulated` says)."""
    p = fit.simulated(dt)
    num = [p["Kp"] * p["TL"], p["Kp"]]
    den = np.polymul([p["TI"], 1.0], [p["TN"], 1.0])
    b, a = bilinear(num, den, fs=1.0 / dt)
    n = int(round(p["tau"] / dt))
    seen = np.concatenate([np.zeros(min(n, e.size)), e[: max(e.size - n, 0)]])
    return lfilter(b, a, seen)


def vaf(measured: np.ndarray, model: np.ndarray) -> float:
    """Variance accounted for, 1 - var(measured - model) / var(measured) (a fraction;
    negative when the model is worse than its mean)."""
    v = float(np.var(measured))
    return float("nan") if v == 0 else 1.0 - float(np.var(measured - model)) / v


def first_order_psd(f: np.ndarray, rms: float, omega: float, dt: float) -> np.ndarray:
    """One-sided spectrum (per Hz) of the discrete first-order remnant (module docstring)."""
    a = math.exp(-omega * dt)
    b2 = rms * rms * (1.0 - a * a)
    return 2.0 * dt * b2 / np.abs(1.0 - a * np.exp(-2j * np.pi * np.asarray(f) * dt)) ** 2


def remnant_estimate(fit: McRuerFit, e: np.ndarray, d: np.ndarray, dt: float) -> RemnantEstimate:
    """The remnant of the fitted operator on one record: heading error ``e`` and helm
    command ``d`` (rad, after the run-in) at step ``dt`` (module docstring)."""
    d = np.asarray(d, float)
    model = fitted_operator_output(fit, np.asarray(e, float), dt)
    n = d - model
    nper = min(n.size, int(round(SEGMENT_S / dt)))
    f, p = welch(n, fs=1.0 / dt, nperseg=nper)
    use = (2 * np.pi * f >= FIT_FROM_RADPS) & (p > 0)
    if use.sum() < 4:
        return RemnantEstimate(float(np.std(n)), float("nan"), vaf(d, model))
    f, p = f[use], p[use]

    def residual(x):
        return np.log(first_order_psd(f, math.exp(x[0]), math.exp(x[1]), dt)) - np.log(p)

    lo, hi = np.log(CORNER_RANGE)
    x0 = [math.log(max(float(np.std(n)), 1e-12)), math.log(2.0)]
    res = least_squares(residual, x0, bounds=([-40.0, lo], [5.0, hi]))
    return RemnantEstimate(math.exp(res.x[0]), math.exp(res.x[1]), vaf(d, model))
