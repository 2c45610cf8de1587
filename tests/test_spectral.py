"""Spectral estimation against scipy.signal and an analytic spectrum."""
import numpy as np
import pytest
from scipy import signal

from shiphandling.analysis.helmsman.cross_spectra import (
    SpectralError,
    blackman_tukey,
    cross_spectra,
    default_nperseg,
    psd,
)


def ar1(n, a, seed):
    rng = np.random.default_rng(seed)
    return signal.lfilter([1.0], [1.0, -a], rng.normal(size=n))


def test_cross_spectra_equal_scipy_csd_welch_coherence():
    x = ar1(20000, 0.9, 0)
    y = signal.lfilter([0.3, 0.2], [1.0, -0.5], x) + 0.1 * ar1(20000, 0.2, 1)
    cs = cross_spectra({"x": x, "y": y}, 0.05, nperseg=1024)
    _, Pxy = signal.csd(x, y, fs=20, nperseg=1024, window="hann")
    _, Pxx = signal.welch(x, fs=20, nperseg=1024, window="hann")
    _, C = signal.coherence(x, y, fs=20, nperseg=1024, window="hann")
    np.testing.assert_allclose(cs("x", "y"), Pxy / (2 * np.pi), rtol=1e-10, atol=1e-18)
    np.testing.assert_allclose(cs("x", "x"), Pxx / (2 * np.pi), rtol=1e-10)
    np.testing.assert_allclose(cs.coherence("x", "y"), C, atol=1e-10)
    np.testing.assert_allclose(cs("y", "x"), np.conj(cs("x", "y")))


@pytest.mark.parametrize("method", ["welch", "bt"])
def test_ar1_spectrum_matches_analytic(method):
    a, dt, n = 0.95, 0.05, 200_000
    x = ar1(n, a, 2)
    if method == "welch":
        w, S = psd(x, dt, nperseg=2048)
    else:
        w, S = blackman_tukey(x, x, dt, max_lag_s=60.0)
        S = S.real
    true = dt / np.pi / np.abs(1 - a * np.exp(-1j * w * dt)) ** 2   # one-sided in omega
    m = (w > 0.2) & (w < 20)
    assert np.median(np.abs(S[m] / true[m] - 1)) < 0.06
    assert np.trapezoid(S, w) == pytest.approx(np.var(x), rel=0.05)


def test_default_segment_length_for_trials():
    assert default_nperseg(10800, 0.05) == 4096           # 9-minute window: 205 s segments
    assert default_nperseg(4000, 0.05) == 1024            # short window: at least 3 segments
    assert default_nperseg(22800, 0.05) == 4096


def test_too_short_and_nan_are_refused_clearly():
    with pytest.raises(SpectralError, match="fewer than the segment length"):
        psd(np.ones(100), 0.05, nperseg=256)
    x = np.ones(5000)
    x[17] = np.nan
    with pytest.raises(SpectralError, match="index 17"):
        psd(x, 0.05)
