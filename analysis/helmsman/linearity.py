"""Is the helmsman a linear operator plus remnant (Fig. 2.7), as (2.6) assumes?

A RESET-type specification test (Ramsey 1969) in the time domain. The helm command
is fitted by a linear ARX model on the heading error and its own past (both
low-passed and decimated to 5 Hz; 16 error lags = 3.2 s, 3 command lags); then the
ARX residual is regressed on nonlinear functions of the error at four lags (squares,
cubes, |e| e, and the error clipped at 0.25 and 0.5 of its rms - the shape of a dead
band or a saturation) and of the ARX prediction (square, cube). For a linear
operator in a loop driven by a Gaussian disturbance every signal is jointly Gaussian,
so those functions carry nothing the linear fit has not used (Bussgang) and the
residual share they explain stays near the share explained by chance. A dead band on
the error or a rate limit on the command leaves a residual those functions predict.

Measured on the project's simulator (A10-10, heavy sea, 10-minute trials, 20 seeds
each): linear McRuer and PID forms with or without remnant explain at most 0.03 of
the residual; a McRuer operator behind a 0.5 deg dead band and a 3 deg/s rate limit
explains 0.11-0.32 without remnant (see the table in docs/analysis.md for the figures with
remnant). ``NONLINEAR_SHARE`` sits between.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy import signal

__all__ = ["LinearityTest", "linearity_test", "NONLINEAR_SHARE"]

NONLINEAR_SHARE = 0.06
"""Residual share explained by the nonlinear terms above which the operator is called
not linear."""

_ERROR_LAGS, _COMMAND_LAGS, _FEATURE_LAGS = 16, 3, (0, 2, 4, 8)


@dataclass(frozen=True)
class LinearityTest:
    """``nonlinear_share``: share of the linear model's residual variance the nonlinear
    terms explain; ``linear_misfit``: the linear residual's share of the command's
    variance; ``nonlinear``: share > ``threshold``."""

    nonlinear_share: float
    linear_misfit: float
    threshold: float
    nonlinear: bool

    def to_dict(self) -> dict:
        return asdict(self)


def _lagged(x: np.ndarray, lags, start: int) -> list[np.ndarray]:
    n = x.size
    return [x[start - j:n - j] for j in lags]


def _fit(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    beta, *_ = np.linalg.lstsq(X, y, rcond=None)
    return y - X @ beta


def linearity_test(e, d, dt: float, threshold: float = NONLINEAR_SHARE) -> LinearityTest:
    """RESET-type test of heading error ``e`` (rad) -> helm command ``d`` (rad)."""
    factor = max(1, int(round(0.2 / dt)))
    e, d = (np.asarray(x, float) for x in (e, d))
    if factor > 1:
        e = signal.decimate(e, factor, ftype="fir", zero_phase=True)
        d = signal.decimate(d, factor, ftype="fir", zero_phase=True)
    e, d = e - e.mean(), d - d.mean()
    start = max(_ERROR_LAGS, _COMMAND_LAGS, max(_FEATURE_LAGS))
    if e.size < start + 50 or np.std(e) == 0 or np.std(d) == 0:
        return LinearityTest(float("nan"), float("nan"), threshold, False)
    ones = np.ones(e.size - start)
    linear = np.column_stack(_lagged(e, range(_ERROR_LAGS), start)
                             + _lagged(d, range(1, _COMMAND_LAGS + 1), start) + [ones])
    y = d[start:]
    residual = _fit(linear, y)
    prediction = (y - residual) / np.std(y - residual)
    feats = []
    for ej in _lagged(e / np.std(e), _FEATURE_LAGS, start):
        feats += [ej**2, ej**3, np.abs(ej) * ej, np.clip(ej, -0.5, 0.5), np.clip(ej, -0.25, 0.25)]
    feats += [prediction**2, prediction**3, ones]
    left = _fit(np.column_stack(feats), residual)
    share = float(1 - np.var(left) / np.var(residual)) if np.var(residual) > 0 else 0.0
    return LinearityTest(share, float(np.var(residual) / np.var(y)), threshold, share > threshold)
