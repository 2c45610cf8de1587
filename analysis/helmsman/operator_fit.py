"""Fit of a McRuer-type operator to a measured describing function (ch. 2.3.2).

Model: G(j w) = Kp (1 + j w TL) / ((1 + j w TI)(1 + j w TN)) e^(-j w tau), fitted by
scipy.optimize.least_squares to the complex logarithm of the estimate (log-gain and
phase errors together), each frequency weighted by 1 / (relative error radius), so
that well-determined points count more; frequencies whose disc exceeds
``FIT_MAX_RELATIVE_RADIUS`` of |G| (phase band over +-17 deg) are left out (measured:
with a remnant of 35 % of the helm's rms they otherwise pull TI to 0.08 s and tau to
1.2 s against a true 1.0 and 0.3). The spread is the parameters' standard
error from the Jacobian at the optimum (cov = s^2 (J^T J)^-1).

The neuromuscular lag TN is not fixed: two models are fitted, TN free (five
parameters) and TN = 0 (four; the delay then stands for both), and the one with the
lower Akaike information criterion (N ln(RSS/N) + 2k over the N weighted residuals)
is reported, with both criteria. Below about 1 rad/s a lag TN and a delay tau shift
the phase alike (w TN against w tau), so they are separately determined only when the
band reaches w ~ 1/TN; their sum, the effective delay tau_e = tau + TN, is always
well determined and is reported with its standard error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from shiphandling.sim.units import wrap_arg

from .describing_function import DescribingFunction

__all__ = ["McRuerFit", "fit_mcruer", "mcruer_response"]

FIT_MAX_RELATIVE_RADIUS = 0.3

_NAMES = ("Kp", "TL", "TI", "tau", "TN")
_LOWER = (1e-6, 0.0, 0.01, 0.0, 0.005)
_UPPER = (1e4, 200.0, 50.0, 3.0, 2.0)


def mcruer_response(omega, Kp, TL, TI, tau, TN=0.2) -> np.ndarray:
    s = 1j * np.asarray(omega, float)
    return Kp * (1 + TL * s) / ((1 + TI * s) * (1 + TN * s)) * np.exp(-s * tau)


@dataclass(frozen=True)
class McRuerFit:
    """The chosen model's ``params`` (Kp rad/rad; TL, TI, tau, TN s) and their standard
    errors ``std`` (0 for a fixed TN); ``model`` "TN free", "TN = 0" or "TN fixed";
    ``aic`` per model tried; the effective delay tau + TN and its standard error."""

    params: dict
    std: dict
    TN: float
    rms_log_error: float
    success: bool
    model: str = "TN fixed"
    aic: dict | None = None
    tau_effective: float = float("nan")
    tau_effective_std: float = float("nan")

    def response(self, omega) -> np.ndarray:
        p = {k: v for k, v in self.params.items() if k != "TN"}
        return mcruer_response(omega, **p, TN=self.TN)

    def to_dict(self) -> dict:
        return {"params": self.params, "std": self.std, "TN": self.TN, "model": self.model,
                "aic": self.aic, "tau_effective_s": self.tau_effective,
                "tau_effective_std_s": self.tau_effective_std,
                "rms_log_error": self.rms_log_error, "success": self.success}


def _one_fit(w, G, weight, TN_fixed: float | None):
    """least_squares over (Kp, TL, TI, tau[, TN]); returns (x5, std5, cov, rss, res)."""
    free = 5 if TN_fixed is None else 4

    def full(p):
        return p if free == 5 else np.append(p, TN_fixed)

    def residual(p):
        d = np.log(mcruer_response(w, *full(p)) / G)
        d = d.real + 1j * wrap_arg(d.imag)
        return np.concatenate([weight * d.real, weight * d.imag])

    x0 = [float(np.median(np.abs(G))), 5.0, 1.0, 0.3, 0.2][:free]
    res = least_squares(residual, x0, bounds=(_LOWER[:free], _UPPER[:free]),
                        x_scale=[x0[0], 5, 1, 0.3, 0.2][:free])
    rss = float(np.sum(res.fun**2))
    s2 = rss / max(res.fun.size - free, 1)
    try:
        cov = np.linalg.inv(res.jac.T @ res.jac) * s2
    except np.linalg.LinAlgError:
        cov = np.full((free, free), np.nan)
    std = np.sqrt(np.maximum(np.diag(cov), 0))
    if free == 4:
        std, cov5 = np.append(std, 0.0), np.zeros((5, 5))
        cov5[:4, :4] = cov
        cov = cov5
    return full(res.x), std, cov, rss, res


def fit_mcruer(df: DescribingFunction, TN: float | None = None) -> McRuerFit:
    """Least-squares McRuer fit over the describing function's band; ``TN`` (s) fixes
    the neuromuscular lag, None chooses between TN free and TN = 0 by AIC."""
    m = df.in_band() & np.isfinite(df.G) & (np.abs(df.G) > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        m &= df.radius / np.abs(df.G) <= FIT_MAX_RELATIVE_RADIUS
    w, G = df.omega[m], df.G[m]
    if w.size < 6:
        raise ValueError(f"only {w.size} frequencies in the band are determined to "
                         f"+-{100 * FIT_MAX_RELATIVE_RADIUS:.0f} %: too few to fit 5 parameters")
    rel = df.radius[m] / np.abs(G)
    weight = 1.0 / np.clip(rel, 0.02, 10.0)
    fits = ({"TN fixed": _one_fit(w, G, weight, TN)} if TN is not None else
            {"TN free": _one_fit(w, G, weight, None), "TN = 0": _one_fit(w, G, weight, 1e-9)})
    n = 2 * w.size
    aic = {name: float(n * np.log(f[3] / n) + 2 * (5 if name == "TN free" else 4))
           for name, f in fits.items()}
    model = min(aic, key=aic.get)
    x, std, cov, _, res = fits[model]
    raw = np.log(mcruer_response(w, *x) / G)
    tau_e_std = float(np.sqrt(max(cov[3, 3] + cov[4, 4] + 2 * cov[3, 4], 0.0)))
    return McRuerFit(dict(zip(_NAMES, map(float, x))), dict(zip(_NAMES, map(float, std))),
                     float(x[4]), float(np.sqrt(np.mean(np.abs(raw) ** 2))), bool(res.success),
                     model, aic, float(x[3] + x[4]), tau_e_std)
