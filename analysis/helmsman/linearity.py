"""Is the helmsman a linear operator plus remnant (Fig. 2.7), as (2.6) assumes?

Two tests in the time domain, on the heading error and the helm command (both
low-passed and decimated to 5 Hz); the operator is called not linear when either
fires.

1. **A RESET-type specification test** (Ramsey 1969). The helm command is fitted by a
   linear ARX model on the error and its own past (16 error lags = 3.2 s, 3 command
   lags); then the ARX residual is regressed on nonlinear functions of the error at
   four lags (squares, cubes, |e| e, and the error clipped at 0.25 and 0.5 of its rms -
   the shape of a dead band or a saturation) and of the ARX prediction (square,
   cube). For a linear operator in a loop driven by a Gaussian disturbance every
   signal is jointly Gaussian, so those functions carry nothing the linear fit has
   not used (Bussgang) and the residual share they explain stays near the share
   explained by chance. A dead band on the error or a rate limit on the command
   leaves a residual those functions predict. The share is not judged when the
   linear residual is under ``MISFIT_FLOOR`` of the command's variance (a noiseless
   linear operator: a share of nothing).
2. **The shape of the command's amplitude distribution.** A linear operator's command
   is its error filtered linearly plus a remnant, so its distribution has the shape
   of the linear prediction's from the error alone (16 error lags, no command lags)
   convolved with the remnant's. A relay, with or without hysteresis, bang-bang helm
   with a dead zone, and a saturated helm put the command on a few levels or its
   limits, whatever the error does (the Bussgang argument cannot see this: the
   equivalent linear gain of a relay fits its command's correlations well). The
   statistic is the Wasserstein-1 distance between the standardised command and the
   standardised linear prediction (the mean absolute difference of their sorted
   values); it does not assume the disturbance Gaussian.

Measured on the project's simulator (A10-10, heavy sea, 10-minute trials, 20 seeds each,
remnant 0 to 5 deg): linear McRuer and PID forms explain at most 0.03 of the residual and
have a distance of at most 0.040; with a 1 deg remnant, a McRuer operator behind a 0.5
deg dead band and a 3 deg/s rate limit explains 0.08-0.13, relays of +-8 deg (with and
without hysteresis) have distances of 0.37-0.45, bang-bang with a dead zone 0.27-0.36, a
saturation at 1.5 deg 0.11-0.23 (see docs/analysis.md). ``NONLINEAR_SHARE`` and
``DISTRIBUTION_DISTANCE`` sit between.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy import signal

__all__ = ["LinearityTest", "linearity_test", "NONLINEAR_SHARE", "DISTRIBUTION_DISTANCE",
           "MISFIT_FLOOR"]

NONLINEAR_SHARE = 0.06
"""Residual share explained by the nonlinear terms above which the operator is called
not linear."""

DISTRIBUTION_DISTANCE = 0.06
"""Wasserstein-1 distance (standardised units) between the command's distribution and
the linear prediction's above which the operator is called not linear."""

MISFIT_FLOOR = 1e-5
"""Linear residual share of the command's variance under which the RESET share is not
judged (numerical noise of a noiseless linear operator is about 1e-8)."""

_ERROR_LAGS, _COMMAND_LAGS, _FEATURE_LAGS = 16, 3, (0, 2, 4, 8)


@dataclass(frozen=True)
class LinearityTest:
    """``nonlinear_share``: share of the linear model's residual variance the nonlinear
    terms explain; ``linear_misfit``: the linear residual's share of the command's
    variance; ``distribution_distance``: test 2's distance; ``nonlinear``: either test
    fired (``threshold``, ``distance_threshold``); ``evidence``: which ("reset",
    "distribution")."""

    nonlinear_share: float
    linear_misfit: float
    threshold: float
    nonlinear: bool
    distribution_distance: float = float("nan")
    distance_threshold: float = DISTRIBUTION_DISTANCE
    evidence: tuple[str, ...] = ()

    def to_dict(self) -> dict:
        d = asdict(self)
        d["evidence"] = list(self.evidence)
        return d


def _lagged(x: np.ndarray, lags, start: int) -> list[np.ndarray]:
    n = x.size
    return [x[start - j:n - j] for j in lags]


def _fit(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    beta, *_ = np.linalg.lstsq(X, y, rcond=None)
    return y - X @ beta


def _standard_sorted(x: np.ndarray) -> np.ndarray:
    return np.sort((x - x.mean()) / np.std(x))


def distribution_distance(command: np.ndarray, prediction: np.ndarray) -> float:
    """Wasserstein-1 distance between the standardised distributions of two samples
    (test 2 of the module docstring)."""
    if np.std(command) == 0 or np.std(prediction) == 0:
        return float("nan")
    a, b = _standard_sorted(command), _standard_sorted(prediction)
    if a.size != b.size:        # quantiles of the shorter at the longer's probabilities
        b = np.interp((np.arange(a.size) + 0.5) / a.size, (np.arange(b.size) + 0.5) / b.size, b)
    return float(np.mean(np.abs(a - b)))


def _decoupled(prediction: np.ndarray, residual: np.ndarray) -> np.ndarray:
    """What the command would be if its residual were independent of the prediction (a
    linear operator's remnant): the residual circularly shifted by a quarter, half and
    three quarters of the record against the prediction, pooled."""
    n = prediction.size
    return np.concatenate([prediction + np.roll(residual, n * k // 4) for k in (1, 2, 3)])


def linearity_test(e, d, dt: float, threshold: float = NONLINEAR_SHARE,
                   distance_threshold: float = DISTRIBUTION_DISTANCE) -> LinearityTest:
    """Both tests of the module docstring, heading error ``e`` (rad) -> helm command
    ``d`` (rad)."""
    factor = max(1, int(round(0.2 / dt)))
    e, d = (np.asarray(x, float) for x in (e, d))
    if factor > 1:
        e = signal.decimate(e, factor, ftype="fir", zero_phase=True)
        d = signal.decimate(d, factor, ftype="fir", zero_phase=True)
    e, d = e - e.mean(), d - d.mean()
    start = max(_ERROR_LAGS, _COMMAND_LAGS, max(_FEATURE_LAGS))
    if e.size < start + 50 or np.std(e) == 0 or np.std(d) == 0:
        return LinearityTest(float("nan"), float("nan"), threshold, False,
                             distance_threshold=distance_threshold)
    ones = np.ones(e.size - start)
    error_lags = _lagged(e, range(_ERROR_LAGS), start)
    linear = np.column_stack(error_lags + _lagged(d, range(1, _COMMAND_LAGS + 1), start) + [ones])
    y = d[start:]
    residual = _fit(linear, y)
    prediction = (y - residual) / np.std(y - residual)
    feats = []
    for ej in _lagged(e / np.std(e), _FEATURE_LAGS, start):
        feats += [ej**2, ej**3, np.abs(ej) * ej, np.clip(ej, -0.5, 0.5), np.clip(ej, -0.25, 0.25)]
    feats += [prediction**2, prediction**3, ones]
    left = _fit(np.column_stack(feats), residual)
    share = float(1 - np.var(left) / np.var(residual)) if np.var(residual) > 0 else 0.0
    misfit = float(np.var(residual) / np.var(y))
    from_error = y - _fit(np.column_stack(error_lags + [ones]), y)
    distance = distribution_distance(y, _decoupled(from_error, y - from_error))
    evidence = tuple(name for name, fired in (
        ("reset", share > threshold and misfit > MISFIT_FLOOR),
        ("distribution", bool(distance > distance_threshold))) if fired)
    return LinearityTest(share, misfit, threshold, bool(evidence), distance, distance_threshold,
                         evidence)
