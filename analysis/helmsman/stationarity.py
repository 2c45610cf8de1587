"""Did the helmsman stay the same operator through the trial (ch. 2.3.2)?

(2.6) estimates one describing function from the whole record, as if the helmsman
were time invariant. A person who learns or tires during a trial is not: a gain that
doubles over ten minutes gives one smooth estimate between the two (crossover +4.6 %,
measured in issue 32) and no hint that it moved.

The test: the record is cut into its first and second half, G_H is estimated on each
by (2.6) with the same Welch segments (a third of a half, so that both have the same
frequencies and several averages), and the change of log |G_H| between the halves is
averaged over the frequencies both resolve to within half of |G_H|, each weighted by
its inverse variance. The variance of a bin's log-gain is sigma^2 / (2 |G|^2), with
sigma^2 the variance of the circular error of (2.6) (analysis.helmsman.
describing_function: E|G_hat - G|^2 = Phi_nn / (n_d gamma_ie^2 Phi_ee)); neighbouring
bins of a Hann-windowed estimate are correlated, so the standard error of the mean is
taken as if only half of the bins were independent. The helmsman is called
``time_varying`` when the change exceeds ``Z`` standard errors and ``MIN_DRIFT_DB``
(a change smaller than that does not matter for the loop measures).

Measured on the project's simulator (A10-10, heavy sea, 10-minute trials, 20 seeds
each; tests/test_identification_quality.py): see docs/analysis.md.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.stats import f as f_dist

from .describing_function import IdentificationError, estimate_describing_function

__all__ = ["StationarityTest", "stationarity_test", "Z", "MIN_DRIFT_DB", "MAX_RELATIVE_RADIUS"]

Z = 3.0
"""Standard errors the change of gain between the halves must exceed."""

MIN_DRIFT_DB = 1.0
"""Smallest change of gain between the halves (dB) called a drift."""

MAX_RELATIVE_RADIUS = 0.5
"""Bins whose confidence radius exceeds this share of |G_H| in either half are not used."""


@dataclass(frozen=True)
class StationarityTest:
    """``drift_db``: mean change of the gain from the first half to the second (dB,
    + = the helmsman's gain grew), ``drift_se_db`` its standard error, ``n_bins`` the
    frequencies it is averaged over (0: not testable, NaNs); ``time_varying``: the
    change exceeds ``z`` standard errors and ``min_drift_db``."""

    drift_db: float
    drift_se_db: float
    n_bins: int
    time_varying: bool
    z: float = Z
    min_drift_db: float = MIN_DRIFT_DB

    def to_dict(self) -> dict:
        return asdict(self)


def _log_gain_and_variance(df):
    """(log |G|, its variance) per bin of one half's estimate."""
    n = max(float(df.n_averages), 1.0 + 1e-6)
    scale = f_dist.ppf(df.confidence, 2, 2 * (n - 1))
    sigma2 = df.radius**2 / scale
    mag = np.abs(df.G)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log(mag), sigma2 / (2 * mag**2)


def stationarity_test(i, e, d, dt: float, band: tuple[float, float] = (0.0, 1.0),
                      confidence: float = 0.95) -> StationarityTest:
    """The test of the module docstring on disturbance ``i``, error ``e`` and helm
    command ``d`` (rad, rad/s) sampled every ``dt`` s."""
    i, e, d = (np.asarray(x, float) for x in (i, e, d))
    half = min(i.size, e.size, d.size) // 2
    segment_s = half * dt / 3
    parts = []
    try:
        for sl in (slice(0, half), slice(half, 2 * half)):
            df, _ = estimate_describing_function(i[sl], e[sl], d[sl], dt, segment_s=segment_s,
                                                 band=band, confidence=confidence)
            parts.append(df)
    except IdentificationError:
        return StationarityTest(float("nan"), float("nan"), 0, False)
    (g1, v1), (g2, v2) = (_log_gain_and_variance(df) for df in parts)
    rel = np.maximum(parts[0].radius / np.abs(parts[0].G), parts[1].radius / np.abs(parts[1].G))
    use = parts[0].in_band() & parts[1].in_band() & np.isfinite(rel) & (rel <= MAX_RELATIVE_RADIUS)
    if not use.any():
        return StationarityTest(float("nan"), float("nan"), 0, False)
    weight = 1.0 / (v1[use] + v2[use])
    drift = float(np.sum(weight * (g2[use] - g1[use])) / np.sum(weight))
    se = float(np.sqrt(2.0 / np.sum(weight)))        # half of the bins independent
    db = 20 / np.log(10)
    drift_db, se_db = drift * db, se * db
    varying = bool(abs(drift_db) > max(Z * se_db, MIN_DRIFT_DB))
    return StationarityTest(drift_db, se_db, int(use.sum()), varying)
