"""Fit of a McRuer-type operator to a measured describing function (ch. 2.3.2).

Model: G(j w) = Kp (1 + j w TL) / ((1 + j w TI)(1 + j w TN)) e^(-j w tau), fitted by
scipy.optimize.least_squares to the complex logarithm of the estimate (log-gain and
phase errors together), each frequency weighted by 1 / (relative error radius), so
that well-determined points count more; frequencies whose disc exceeds
``FIT_MAX_RELATIVE_RADIUS`` of |G| (phase band over +-17 deg) are left out (measured:
with a remnant of 35 % of the helm's rms they otherwise pull TI to 0.08 s and tau to
1.2 s against a true 1.0 and 0.3). The spread is the parameters' standard
error from the Jacobian at the optimum (cov = s^2 (J^T J)^-1).

The lags are not fixed. Three models are fitted: TI and TN free (five parameters), TN = 0
(one lag, TI; the delay then stands for the neuromuscular lag) and TI = TN = 0 (a pure
lead, as the virtual participants of sim.human_operators steer), and the one with the
lowest Akaike information criterion (N ln(RSS/N) + 2k over the N weighted residuals) is
reported, with every criterion. The two lags enter the model alike, so a model with one
lag free and the other's name would be the same model: its one lag is always called TI.
Below about 1 rad/s a lag and a delay shift the phase alike (w T against w tau), so tau,
TI and TN are separately determined only when the band reaches w ~ 1/T. Two sums are
reported with their standard errors: the effective delay tau_e = tau + TN, which
excludes a lag TI the fit finds (NaN, withheld, when tau or TN ends on a bound: a lag TI
has then taken the delay's place, and the Jacobian's figure is no standard error), and the
total lag tau + TI + TN, which is what the band determines whichever of them holds it. Measured on the default study (2026-12-24): with
only TI and TN free or TN = 0 on offer, the fit put a lag TI of 0.26-0.62 s where the
delay was and read tau + TN = 0.000 s (tau on its lower bound) in 8 of 16 main trials,
against a planted 0.36-0.51 s; with the pure lead on offer AIC chose it in 15 of the
16, and the total lag read 0.12-0.62 s, within 1.8 standard errors of the planted tau +
TN in each. The free parameters that end on a bound are named (``at_bound``: their
standard error is not one).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

from shiphandling.sim.units import wrap_arg

from .describing_function import DescribingFunction

__all__ = ["MODELS", "McRuerFit", "fit_mcruer", "mcruer_response"]

FIT_MAX_RELATIVE_RADIUS = 0.3

_NAMES = ("Kp", "TL", "TI", "tau", "TN")
_LOWER = (1e-6, 0.0, 0.01, 0.0, 0.005)
_UPPER = (1e4, 200.0, 50.0, 3.0, 2.0)

ABSENT = 1e-9
"""The value a lag left out of a model is fixed at (s): a first-order lag of 1 ns, no
lag in the band, and still > 0 for the Tustin discretisation of the virtual helmsmen."""


def mcruer_response(omega, Kp, TL, TI, tau, TN=0.2) -> np.ndarray:
    s = 1j * np.asarray(omega, float)
    return Kp * (1 + TL * s) / ((1 + TI * s) * (1 + TN * s)) * np.exp(-s * tau)


@dataclass(frozen=True)
class McRuerFit:
    """The chosen model's ``params`` (Kp rad/rad; TL, TI, tau, TN s) and their standard
    errors ``std`` (0 for a fixed lag); ``model`` one of :data:`MODELS` or "TN fixed";
    ``aic`` per model tried; the effective delay tau + TN and the total lag tau + TI + TN,
    each with its standard error; the free parameters that ended on a bound of the search
    (``at_bound``)."""

    params: dict
    std: dict
    TN: float
    rms_log_error: float
    success: bool
    model: str = "TN fixed"
    aic: dict | None = None
    tau_effective: float = float("nan")
    tau_effective_std: float = float("nan")
    at_bound: tuple = ()
    total_lag: float = float("nan")
    total_lag_std: float = float("nan")

    def response(self, omega) -> np.ndarray:
        p = {k: v for k, v in self.params.items() if k != "TN"}
        return mcruer_response(omega, **p, TN=self.TN)

    def simulated(self, dt: float) -> dict:
        """Kp, TL, TI, tau, TN (s) for a discrete simulation at step ``dt``. A model
        without either lag (TI = TN = 0) is not proper: Tustin's rule would give it a pole
        at z = -1, whose output grows at the Nyquist frequency. Its neuromuscular lag is
        simulated as one step, taken off the delay (down to 0): a lag dt and a delay dt
        differ by (w dt)^3 / 3 rad of phase and 0.01 dB at 1 rad/s for dt = 0.05 s."""
        p = dict(self.params, TN=self.TN)
        if p["TI"] <= ABSENT and p["TN"] <= ABSENT:
            p["TN"], p["tau"] = dt, max(p["tau"] - dt, 0.0)
        return p

    def to_dict(self) -> dict:
        return {"params": self.params, "std": self.std, "TN": self.TN, "model": self.model,
                "aic": self.aic, "tau_effective_s": self.tau_effective,
                "tau_effective_std_s": self.tau_effective_std, "total_lag_s": self.total_lag,
                "total_lag_std_s": self.total_lag_std, "at_bound": list(self.at_bound),
                "rms_log_error": self.rms_log_error, "success": self.success}


MODELS = {"TN free": {}, "TN = 0": {"TN": ABSENT}, "TI = 0, TN = 0": {"TI": ABSENT, "TN": ABSENT}}
"""The models compared by AIC: each fixes the named lags and fits the rest."""


def _one_fit(w, G, weight, fixed: dict):
    """least_squares over the parameters not in ``fixed`` (name -> value), with the
    model's analytic Jacobian (d log G / d p: 1/Kp, s/(1 + TL s), -s/(1 + TI s), -s,
    -s/(1 + TN s); the phase's wrap does not change it); returns
    (x5, std5, cov5, rss, result, at_bound) with 0 standard errors for the fixed ones and
    the free parameters that end on a bound (their standard error is not one)."""
    free = [i for i, name in enumerate(_NAMES) if name not in fixed]
    x_fixed = np.array([fixed.get(name, np.nan) for name in _NAMES])
    start = np.array([float(np.median(np.abs(G))), 5.0, 1.0, 0.3, 0.2])

    def full(p):
        x = x_fixed.copy()
        x[free] = p
        return x

    def residual(p):
        d = np.log(mcruer_response(w, *full(p)) / G)
        d = d.real + 1j * wrap_arg(d.imag)
        return np.concatenate([weight * d.real, weight * d.imag])

    s = 1j * w

    def jacobian(p):
        Kp, TL, TI, tau, TN = full(p)
        dlog = np.array([np.full_like(s, 1.0 / Kp), s / (1 + TL * s), -s / (1 + TI * s),
                         -s, -s / (1 + TN * s)])[free].T            # d log G(jw) / d p
        return np.concatenate([weight[:, None] * dlog.real, weight[:, None] * dlog.imag])

    lower, upper = np.array(_LOWER)[free], np.array(_UPPER)[free]
    res = least_squares(residual, start[free], jac=jacobian, bounds=(lower, upper),
                        x_scale=start[free])
    rss = float(np.sum(res.fun**2))
    s2 = rss / max(res.fun.size - len(free), 1)
    try:
        cov_free = np.linalg.inv(res.jac.T @ res.jac) * s2
    except np.linalg.LinAlgError:
        cov_free = np.full((len(free), len(free)), np.nan)
    cov = np.zeros((5, 5))
    cov[np.ix_(free, free)] = cov_free
    std = np.sqrt(np.maximum(np.diag(cov), 0))
    span = upper - lower
    on_bound = (res.x - lower <= 1e-6 * span) | (upper - res.x <= 1e-6 * span)
    at_bound = tuple(_NAMES[i] for i, b in zip(free, on_bound) if b)
    return full(res.x), std, cov, rss, res, at_bound


def fit_mcruer(df: DescribingFunction, TN: float | None = None) -> McRuerFit:
    """Least-squares McRuer fit over the describing function's band; ``TN`` (s) fixes
    the neuromuscular lag (TI free), None chooses among :data:`MODELS` by AIC."""
    m = df.in_band() & np.isfinite(df.G) & (np.abs(df.G) > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        m &= df.radius / np.abs(df.G) <= FIT_MAX_RELATIVE_RADIUS
    w, G = df.omega[m], df.G[m]
    if w.size < 6:
        raise ValueError(f"only {w.size} frequencies in the band are determined to "
                         f"+-{100 * FIT_MAX_RELATIVE_RADIUS:.0f} %: too few to compare the models (6 "
                         "needed, for up to 5 parameters)")
    rel = df.radius[m] / np.abs(G)
    weight = 1.0 / np.clip(rel, 0.02, 10.0)
    models = {"TN fixed": {"TN": TN}} if TN is not None else MODELS
    fits = {name: _one_fit(w, G, weight, fixed) for name, fixed in models.items()}
    n = 2 * w.size
    aic = {name: float(n * np.log(fits[name][3] / n) + 2 * (5 - len(fixed)))
           for name, fixed in models.items()}
    model = min(aic, key=aic.get)
    x, std, cov, _, res, at_bound = fits[model]
    raw = np.log(mcruer_response(w, *x) / G)
    delay_known = not {"tau", "TN"} & set(at_bound)
    nan = float("nan")
    return McRuerFit(dict(zip(_NAMES, map(float, x))), dict(zip(_NAMES, map(float, std))),
                     float(x[4]), float(np.sqrt(np.mean(np.abs(raw) ** 2))), bool(res.success),
                     model, aic, float(x[3] + x[4]) if delay_known else nan,
                     _sum_std(cov, [3, 4]) if delay_known else nan, at_bound,
                     float(x[2] + x[3] + x[4]), _sum_std(cov, [2, 3, 4]))


def _sum_std(cov: np.ndarray, index: list[int]) -> float:
    """Standard error of the sum of the parameters ``index`` from their covariance."""
    return float(np.sqrt(max(cov[np.ix_(index, index)].sum(), 0.0)))
