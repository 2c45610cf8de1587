"""Spectral estimation in circular frequency, on top of scipy.signal.

Conventions: one-sided densities in omega (rad/s), so that the variance of x is
the integral of S_xx(omega) d omega over omega > 0; S(omega) = S_Hz(f) / (2 pi).
Cross-spectra follow scipy.signal.csd: S_xy = E[conj(X) Y], so the transfer
function from x to y is S_xy / S_xx.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

__all__ = ["SpectralError", "psd", "band_powers", "compare_band_powers", "default_nperseg"]


class SpectralError(ValueError):
    """A series cannot be estimated as asked (too short, constant, non-finite)."""


def default_nperseg(n: int, dt: float, target_s: float = 200.0, min_segments: int = 4) -> int:
    """Segment length: about ``target_s`` seconds, but at least ``min_segments``
    half-overlapping segments in the record; a power of two for the FFT."""
    want = int(target_s / dt)
    cap = max(16, 2 * n // (min_segments + 1))
    seg = min(want, cap)
    return int(2 ** np.floor(np.log2(max(seg, 16))))


def _check(x: np.ndarray, name: str, nperseg: int) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise SpectralError(f"{name} must be one-dimensional, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise SpectralError(f"{name} contains NaN or infinite samples "
                            f"(first at index {int(np.flatnonzero(~np.isfinite(x))[0])})")
    if x.size < nperseg:
        raise SpectralError(f"{name} has {x.size} samples, fewer than the segment length {nperseg}")
    return x


def psd(x, dt: float, nperseg: int | None = None, window: str = "hann",
        overlap: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Welch auto-spectrum of ``x`` sampled every ``dt`` s: (omega rad/s, S rad-units^2 s)."""
    x = np.asarray(x, dtype=float)
    nperseg = nperseg or default_nperseg(x.size, dt)
    x = _check(x, "series", nperseg)
    f, P = signal.welch(x, fs=1.0 / dt, window=window, nperseg=nperseg,
                        noverlap=int(overlap * nperseg), detrend="constant")
    return 2 * np.pi * f, P / (2 * np.pi)


def band_powers(omega: np.ndarray, S: np.ndarray, edges) -> np.ndarray:
    """Power of a gridded one-sided density between consecutive ``edges`` (rad/s)."""
    dw = omega[1] - omega[0]
    c = np.concatenate([[0.0], np.cumsum(S) * dw])
    cell = np.concatenate([omega - dw / 2, [omega[-1] + dw / 2]])
    return np.diff(np.interp(edges, cell, c))


@dataclass(frozen=True)
class BandComparison:
    """Estimated over target power per band; edges in rad/s."""

    edges: np.ndarray
    target: np.ndarray
    estimate: np.ndarray

    @property
    def ratio(self) -> np.ndarray:
        return self.estimate / self.target

    @property
    def worst_error(self) -> float:
        return float(np.max(np.abs(self.ratio - 1.0)))


def compare_band_powers(omega_est, S_est, omega_tgt, S_tgt, band: tuple[float, float],
                        n_bands: int = 8, guard: float = 0.0) -> BandComparison:
    """Band-averaged comparison of an estimate with a target over ``band`` (rad/s).

    The band is cut into ``n_bands`` equal bands; ``guard`` (rad/s) widens the two
    outer bands by the estimator's resolution so that leakage of a peak sitting on
    the band edge is counted where the target puts it.
    """
    lo, hi = band
    edges = np.linspace(lo, hi, n_bands + 1)
    edges[0], edges[-1] = max(lo - guard, 0.0), hi + guard
    return BandComparison(edges, band_powers(np.asarray(omega_tgt), np.asarray(S_tgt), edges),
                          band_powers(np.asarray(omega_est), np.asarray(S_est), edges))
