"""Disturbance time series: a 20-minute series at 20 Hz, and a batch of 1,000.

Baseline: a straightforward per-component loop of sines, i(t) = sum_k a_k cos(w_k t + phi_k),
one vectorised cos over all samples per component, with the same amplitudes and
phases; timed on one series (and the batch figure extrapolated from it, stated).
Target: the batch of 1,000 in under 2 s.
"""
import time

import numpy as np

from shiphandling.shipdata.seas import load_sea
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.disturbance import random_phase_series, yaw_disturbance_spectrum

DURATION, DT = 1200.0, 0.05


def loop_of_sines(spectrum, rng):
    N = int(round(DURATION / DT))
    dw = 2 * np.pi / (N * DT)
    k = np.arange(N // 2 + 1)
    amp = np.sqrt(2.0 * np.maximum(spectrum.band_powers((np.arange(k.size + 1) - 0.5) * dw), 0))
    amp[0] = 0.0
    amp[-1] = 0.0
    phases = rng.uniform(0.0, 2 * np.pi, size=k.size)
    t = np.arange(N) * DT
    x = np.zeros(N)
    for j in range(1, k.size - 1):
        x += amp[j] * np.cos(k[j] * dw * t + phases[j])
    return x


def main():
    spectrum = yaw_disturbance_spectrum(load_ship("E10-10"), load_sea("standard"))
    t0 = time.perf_counter()
    ref = loop_of_sines(spectrum, np.random.default_rng(1))
    t_loop = time.perf_counter() - t0
    t0 = time.perf_counter()
    one = random_phase_series(spectrum, DURATION, DT, np.random.default_rng(1))
    t_one = time.perf_counter() - t0
    assert np.allclose(ref, one, atol=1e-12 * np.max(np.abs(ref))), "methods disagree"
    t0 = time.perf_counter()
    batch = random_phase_series(spectrum, DURATION, DT, np.random.default_rng(2), n_series=1000)
    t_batch = time.perf_counter() - t0
    print(f"series: {DURATION:.0f} s at {1 / DT:.0f} Hz = {one.size} samples, "
          f"{one.size // 2 - 1} sine components (methods agree to 1e-12)")
    print(f"baseline loop of sines, 1 series:          {t_loop:8.3f} s")
    print(f"random_phase_series (inverse FFT), 1:      {t_one:8.4f} s   ratio {t_loop / t_one:8.0f}x")
    print(f"random_phase_series, batch of {batch.shape[0]}:       {t_batch:8.3f} s   "
          f"(target < 2 s; loop extrapolated to 1000: {1000 * t_loop:.0f} s, "
          f"ratio {1000 * t_loop / t_batch:,.0f}x)")


if __name__ == "__main__":
    main()
