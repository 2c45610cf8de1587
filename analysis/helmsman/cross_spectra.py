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

from shiphandling.sim.disturbance import grid_band_powers

__all__ = ["SpectralError", "psd", "band_powers", "compare_band_powers", "default_nperseg",
           "CrossSpectra", "cross_spectra", "blackman_tukey", "welch_dof"]


class SpectralError(ValueError):
    """A series cannot be estimated as asked (too short, constant, non-finite)."""


def default_nperseg(n: int, dt: float, target_s: float = 200.0) -> int:
    """Welch segment length: the largest power of two not above ``target_s`` seconds
    (rounded to the nearest power of two) nor half the record (so that 50%-overlapped
    segments give at least three averages). 10-minute windows at 20 Hz get 4096
    samples (205 s, resolution 0.031 rad/s, four segments)."""
    want = 2 ** int(np.round(np.log2(max(target_s / dt, 16))))
    cap = 2 ** int(np.floor(np.log2(max(n // 2, 16))))
    return int(min(want, cap))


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


band_powers = grid_band_powers
"""Power of a gridded one-sided density between consecutive edges (rad/s)."""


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


def welch_dof(n_segments: int, overlap: float = 0.5, window: str = "hann",
              nperseg: int = 1024) -> float:
    """Equivalent number of independent averages of a Welch estimate (Welch 1967).

    Periodograms of segments shifted by j steps are correlated by c_j^2 with
    c_j = sum w[n] w[n + j step] / sum w^2 (computed from the window itself); the
    variance of the average of K segments is 1 + 2 sum_j (1 - j/K) c_j^2 times that of
    K independent ones. Hann: c = 0.167 at 50% overlap; 0.659 and 0.167 at 75%.
    """
    K = int(n_segments)
    if K < 2:
        return float(max(K, 1))
    w = signal.get_window(window, nperseg)
    step = nperseg - int(overlap * nperseg)
    ratio = 1.0
    for j in range(1, K):
        shift = j * step
        if shift >= nperseg:
            break
        c = np.dot(w[:-shift], w[shift:]) / np.dot(w, w)
        ratio += 2 * (1 - j / K) * c**2
    return K / ratio


@dataclass(frozen=True)
class CrossSpectra:
    """Auto- and cross-spectra of several signals from one set of segment FFTs.

    ``S[(a, b)]`` is S_ab(omega) = E[conj(A) B] (scipy.signal.csd's convention), one-sided
    in omega (rad/s); ``n_segments`` averaged segments, ``nperseg`` samples each.
    """

    omega: np.ndarray
    S: dict
    n_segments: int
    nperseg: int
    overlap: float
    window: str = "hann"

    def __call__(self, a: str, b: str) -> np.ndarray:
        return self.S[(a, b)]

    def coherence(self, a: str, b: str) -> np.ndarray:
        """Magnitude-squared coherence |S_ab|^2 / (S_aa S_bb)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            g = np.abs(self.S[(a, b)]) ** 2 / (self.S[(a, a)].real * self.S[(b, b)].real)
        return np.nan_to_num(g, nan=0.0)

    @property
    def dof(self) -> float:
        """Equivalent independent averages (tapers are orthogonal: K for multitaper)."""
        if self.window == "dpss":
            return float(self.n_segments)
        return welch_dof(self.n_segments, self.overlap, self.window, self.nperseg)


def cross_spectra(signals: dict, dt: float, nperseg: int | None = None, window: str = "hann",
                  overlap: float = 0.5, method: str = "welch", NW: float = 2.0) -> CrossSpectra:
    """Auto- and cross-spectra of every pair of ``signals`` (name -> 1-D array).

    ``method="welch"``: each signal is segmented, detrended (mean), windowed and
    transformed once; all pair products are averaged from those FFTs (equal to
    scipy.signal.csd / welch with the same keywords). ``method="multitaper"``: the
    whole record is tapered by the K = 2 NW - 1 DPSS tapers
    (scipy.signal.windows.dpss) and the K products averaged: full-record resolution
    (half-bandwidth NW / T) with little leakage, which keeps the low-frequency end of
    a 5-20 minute record usable; ``n_segments`` is then K.
    """
    names = list(signals)
    n = min(np.asarray(v).size for v in signals.values())
    if method == "multitaper":
        nperseg = n
    elif method == "welch":
        nperseg = nperseg or default_nperseg(n, dt)
    else:
        raise SpectralError(f"method must be 'welch' or 'multitaper', got {method!r}")
    X = np.vstack([_check(np.asarray(signals[k], float)[:n], k, nperseg) for k in names])
    if method == "multitaper":
        K = max(1, int(2 * NW) - 1)
        win = signal.windows.dpss(n, NW, K)                       # (K, n), unit energy
        segs = (X - X.mean(axis=-1, keepdims=True))[:, None, :]
        F = np.fft.rfft(segs * win[None, :, :], axis=-1)
        n_seg, overlap, scale = K, 0.0, dt
    else:
        step = nperseg - int(overlap * nperseg)
        n_seg = 1 + (n - nperseg) // step
        win = signal.get_window(window, nperseg)
        idx = np.arange(nperseg)[None, :] + step * np.arange(n_seg)[:, None]
        segs = X[:, idx]                                          # (signals, segments, nperseg)
        segs = segs - segs.mean(axis=-1, keepdims=True)
        F = np.fft.rfft(segs * win, axis=-1)
        scale = dt / np.sum(win**2)
    one_sided = np.full(F.shape[-1], 2.0)
    one_sided[0] = 1.0
    if nperseg % 2 == 0:
        one_sided[-1] = 1.0
    S = {}
    for a_i, a in enumerate(names):
        for b_i, b in enumerate(names):
            if b_i < a_i:
                S[(a, b)] = np.conj(S[(b, a)])
                continue
            prod = np.mean(np.conj(F[a_i]) * F[b_i], axis=0) * scale * one_sided / (2 * np.pi)
            S[(a, b)] = prod.real if a == b else prod
    omega = 2 * np.pi * np.fft.rfftfreq(nperseg, dt)
    return CrossSpectra(omega, S, int(n_seg), int(nperseg), overlap,
                        "dpss" if method == "multitaper" else window)


def blackman_tukey(x, y, dt: float, max_lag_s: float, n_omega: int = 512):
    """Blackman-Tukey cross-spectrum S_xy(omega), one-sided in omega (rad/s).

    The biased cross-correlation R_xy(tau) = E[x(t) y(t + tau)] up to |tau| = max_lag_s
    is tapered by a Hann lag window and Fourier transformed:
    S_xy(omega) = (1/pi) sum_tau w(tau) R_xy(tau) e^{-j omega tau} dt (the seed's method,
    ch. 2.3.2). Returns (omega, S_xy) on ``n_omega`` frequencies up to Nyquist.
    """
    x = np.asarray(x, float) - np.mean(x)
    y = np.asarray(y, float) - np.mean(y)
    n = min(x.size, y.size)
    M = int(round(max_lag_s / dt))
    if not 1 <= M < n:
        raise SpectralError(f"max lag {max_lag_s} s needs 1 <= lag samples < {n}, got {M}")
    full = signal.correlate(y[:n], x[:n], mode="full", method="fft") / n   # lag k: sum x(t) y(t+k)
    mid = n - 1
    lags = np.arange(-M, M + 1)
    R = full[mid + lags]
    w = 0.5 * (1 + np.cos(np.pi * lags / (M + 1)))
    omega = np.linspace(0.0, np.pi / dt, n_omega)
    S = (w * R) @ np.exp(-1j * np.outer(lags * dt, omega)) * dt / np.pi
    return omega, (S.real if x is y else S)
