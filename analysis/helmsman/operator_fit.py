"""Fit of a McRuer-type operator to a measured describing function (ch. 2.3.2).

Model: G(j w) = Kp (1 + j w TL) / ((1 + j w TI)(1 + j w TN)) e^(-j w tau), fitted by
scipy.optimize.least_squares to the complex logarithm of the estimate (log-gain and
phase errors together), each frequency weighted by 1 / (relative error radius), so
that well-determined points count more. The spread is the parameters' standard
error from the Jacobian at the optimum (cov = s^2 (J^T J)^-1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from .describing_function import DescribingFunction

__all__ = ["McRuerFit", "fit_mcruer", "mcruer_response"]

_NAMES = ("Kp", "TL", "TI", "tau")


def mcruer_response(omega, Kp, TL, TI, tau, TN=0.2) -> np.ndarray:
    s = 1j * np.asarray(omega, float)
    return Kp * (1 + TL * s) / ((1 + TI * s) * (1 + TN * s)) * np.exp(-s * tau)


@dataclass(frozen=True)
class McRuerFit:
    params: dict
    std: dict
    TN: float
    rms_log_error: float
    success: bool

    def response(self, omega) -> np.ndarray:
        return mcruer_response(omega, **self.params, TN=self.TN)

    def to_dict(self) -> dict:
        return {"params": self.params, "std": self.std, "TN": self.TN,
                "rms_log_error": self.rms_log_error, "success": self.success}


def fit_mcruer(df: DescribingFunction, TN: float = 0.2) -> McRuerFit:
    """Least-squares McRuer fit over the describing function's band."""
    m = df.in_band() & np.isfinite(df.G) & (np.abs(df.G) > 0)
    w, G = df.omega[m], df.G[m]
    if w.size < 5:
        raise ValueError(f"only {w.size} frequencies in the band: too few to fit 4 parameters")
    rel = np.where(np.isfinite(df.radius[m]), df.radius[m] / np.abs(G), 1.0)
    weight = 1.0 / np.clip(rel, 0.02, 10.0)

    def residual(p):
        d = np.log(mcruer_response(w, *p, TN=TN) / G)
        d = d.real + 1j * np.angle(np.exp(1j * d.imag))
        return np.concatenate([weight * d.real, weight * d.imag])

    x0 = [float(np.median(np.abs(G))), 5.0, 1.0, 0.3]
    res = least_squares(residual, x0, bounds=([1e-6, 0, 0.01, 0], [1e4, 200, 50, 3]),
                        x_scale=[x0[0], 5, 1, 0.3])
    dof = max(res.fun.size - 4, 1)
    s2 = float(np.sum(res.fun**2) / dof)
    try:
        cov = np.linalg.inv(res.jac.T @ res.jac) * s2
        std = np.sqrt(np.maximum(np.diag(cov), 0))
    except np.linalg.LinAlgError:
        std = np.full(4, np.nan)
    raw = np.log(mcruer_response(w, *res.x, TN=TN) / G)
    return McRuerFit(dict(zip(_NAMES, map(float, res.x))), dict(zip(_NAMES, map(float, std))),
                     TN, float(np.sqrt(np.mean(np.abs(raw) ** 2))), bool(res.success))
