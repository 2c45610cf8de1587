"""The yaw-rate disturbance i(t) of a trial: its spectrum (4.19) and seeded time series.

The disturbance is a yaw rate added at the ship's output (sim.core). Its target
spectrum for a ship in a sea state is (4.19)::

    S_i(omega) = |s psi / delta|^2 S_dW(omega) + S_psi_dot_w(omega)

with the gust part of the equivalent rudder S_dW (4.16)-(4.18) and the wave part
S_psi_dot_w(omega_e) = omega_e^2 |H_psi(omega)|^2 S_w(omega) seen at encounter
frequency (4.8)-(4.10). The seed prints 1/omega_e^2 in (4.10); turning a heading
RAO into a rate multiplies by omega_e^2, which is what is done here.

Time series (documented choice): a random-phase sum of sines on the FFT grid of
the trial, i(t) = sum_k a_k cos(omega_k t + phi_k), a_k = sqrt(2 S(omega_k) d omega),
omega_k = k d omega, d omega = 2 pi / (N dt), phases uniform from the trial's
``numpy.random.Generator``; summed by an inverse real FFT, so the series is
periodic over the trial and its variance equals the discretised integral of S.

Multisine (for the Fourier-coefficient method): lines on integer multiples of
1 / T_measure (Hz), by default the prime multiples inside the band (harmonics
and sums of two odd primes never fall on another excited line), amplitudes from
the spectrum's power over each line's share of the band, and low-crest-factor
phases (Schroeder start, then iterative peak clipping).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import sea_spectra as spectra
from .core import DEFAULT_DT
from .sea import SeaState
from .ship import ShipParams

__all__ = [
    "DisturbanceSpectrum",
    "yaw_disturbance_spectrum",
    "random_phase_series",
    "MultisineDesign",
    "design_multisine",
    "multisine_series",
    "primes_between",
    "grid_band_powers",
]

_WAVE_OMEGA_MAX = 6.0   # rad/s: upper end of the fine wave-frequency grid


def grid_band_powers(omega: np.ndarray, S: np.ndarray, edges) -> np.ndarray:
    """Power of a density S on the uniform grid ``omega`` between consecutive ``edges``:
    the rectangle-rule cumulative integral over the grid cells, interpolated at the
    edges (energy-preserving, so narrow peaks keep their power)."""
    dw = omega[1] - omega[0]
    c = np.concatenate([[0.0], np.cumsum(S) * dw])
    cell = np.concatenate([omega - dw / 2, [omega[-1] + dw / 2]])
    return np.diff(np.interp(edges, cell, c))


@dataclass(frozen=True)
class DisturbanceSpectrum:
    """Yaw-rate disturbance spectrum (4.19) on a uniform grid. (rad/s)^2 s.

    ``omega[0]`` is 0; ``wind`` and ``wave`` are the two parts, ``total`` their sum.
    """

    omega: np.ndarray
    wind: np.ndarray
    wave: np.ndarray
    equivalent_rudder_f_deg: float
    apparent_wind_mps: float
    apparent_wind_dir_deg: float

    @property
    def total(self) -> np.ndarray:
        return self.wind + self.wave

    @property
    def d_omega(self) -> float:
        return float(self.omega[1] - self.omega[0])

    def band_powers(self, edges, part: str = "total") -> np.ndarray:
        """Power (rad/s)^2 between consecutive ``edges`` (rad/s), energy-preserving."""
        return grid_band_powers(self.omega, getattr(self, part), edges)

    def variance(self, part: str = "total") -> float:
        """Integral of the spectrum (rad/s)^2 by the rectangle rule on the grid."""
        return float(np.sum(getattr(self, part)) * self.d_omega)

    def power_band(self, fraction: float = 0.95) -> tuple[float, float]:
        """Smallest central band (rad/s) holding ``fraction`` of the power
        (equal tails of (1 - fraction)/2 on each side)."""
        c = np.cumsum(self.total) * self.d_omega
        if c[-1] <= 0:
            raise spectra.SpectrumError("the disturbance spectrum is zero (calm sea?)")
        tail = (1 - fraction) / 2
        lo = self.omega[np.searchsorted(c, tail * c[-1])]
        hi = self.omega[min(np.searchsorted(c, (1 - tail) * c[-1]), c.size - 1)]
        return float(lo), float(hi)

    def peaks(self) -> dict:
        """Peak frequencies (rad/s) of the wind part, the wave part and the total."""
        out = {}
        for part in ("wind", "wave", "total"):
            s = getattr(self, part)
            out[part] = float(self.omega[int(np.argmax(s))]) if np.max(s) > 0 else None
        return out


def yaw_disturbance_spectrum(
    ship: ShipParams, sea: SeaState, omega_max: float = 10.0, d_omega: float = 0.001,
) -> DisturbanceSpectrum:
    """S_i(omega) of (4.19) for ``ship`` in ``sea`` on 0, d_omega, ..., omega_max (rad/s).

    The equivalent-rudder coefficient is the sea's ``f_deg`` when set, else the
    ship's Table 4.2 value at the sea's wind direction (``ShipParams.wind_f_deg``),
    else the stand-in of sim.sea_spectra; the wave RAO is the sea's tabulated ``rao``
    when it has one, else the stand-in."""
    if not (d_omega > 0 and omega_max > d_omega and math.isfinite(omega_max)):
        raise spectra.SpectrumError(
            f"empty frequency band: need 0 < d_omega < omega_max, got d_omega={d_omega!r}, "
            f"omega_max={omega_max!r} rad/s")
    n = int(math.floor(omega_max / d_omega)) + 1
    omega = np.arange(n) * d_omega
    # wind: (4.11), (4.13)-(4.18), then through the ship (4.5)
    U_A, gamma_A = spectra.apparent_wind(ship.disturbance_speed, sea.wind_mps, sea.gamma_T)
    f_deg = sea.f_deg if sea.f_deg is not None else ship.wind_f_deg_at(sea.gamma_T)
    f_rad = spectra.equivalent_rudder_coefficient(gamma_A, f_deg)
    wind = spectra.ship_yaw_rate_gain_sq(ship, omega) * spectra.gust_rudder_spectrum(
        omega, f_rad, sea.wind_mps, ship.disturbance_speed, sea.gamma_T, sea.drag)
    # waves: (4.8)-(4.10), energy-preserving deposit on the encounter grid
    wave = np.zeros(n)
    if sea.wave_height_m > 0:
        fine_dw = min(d_omega / 8.0, 0.002)
        w_fine = np.arange(1, int(_WAVE_OMEGA_MAX / fine_dw) + 1) * fine_dw
        if sea.rao is not None:
            rao = spectra.TabulatedRAO(*sea.rao)(w_fine)
        else:
            rao = spectra.default_yaw_rao(w_fine, ship.L, sea.chi, sea.C_psi)
        we = spectra.encounter_frequency(w_fine, ship.disturbance_speed, sea.chi)
        density = we**2 * rao**2 * spectra.issc_wave_spectrum(w_fine, sea.wave_height_m,
                                                               sea.wave_period_s)
        wave = spectra.deposit_encountered(w_fine, density, ship.disturbance_speed, sea.chi,
                                            omega)
    wind[0] = wave[0] = 0.0
    return DisturbanceSpectrum(
        omega=omega, wind=wind, wave=wave,
        equivalent_rudder_f_deg=f_rad / spectra.DEG, apparent_wind_mps=U_A,
        apparent_wind_dir_deg=gamma_A / spectra.DEG,
    )


def _check_timing(duration_s: float, dt: float) -> int:
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise spectra.SpectrumError(f"duration must be > 0 s, got {duration_s!r}")
    if not (math.isfinite(dt) and 0 < dt < duration_s):
        raise spectra.SpectrumError(f"dt must be in (0, duration) s, got {dt!r}")
    return int(round(duration_s / dt))


def random_phase_series(
    spectrum: DisturbanceSpectrum, duration_s: float, dt: float,
    rng: np.random.Generator, n_series: int | None = None,
) -> np.ndarray:
    """Seeded random-phase sum of sines with spectrum ``spectrum.total``.

    Returns i at t = k dt, k = 0..N-1, N = round(duration/dt): shape (N,) or
    (n_series, N). The spectrum is linearly interpolated onto the FFT grid
    omega_k = 2 pi k / (N dt) by the power in each line's cell
    [omega_k - d omega/2, omega_k + d omega/2] (energy-preserving, so narrow peaks
    keep their variance); the Nyquist and zero lines are left empty.
    """
    N = _check_timing(duration_s, dt)
    dw = 2 * np.pi / (N * dt)
    k = np.arange(N // 2 + 1)
    amp = np.sqrt(2.0 * np.maximum(spectrum.band_powers((np.arange(k.size + 1) - 0.5) * dw), 0.0))
    amp[0] = 0.0
    if N % 2 == 0:
        amp[-1] = 0.0
    shape = (k.size,) if n_series is None else (n_series, k.size)
    phases = rng.uniform(0.0, 2 * np.pi, size=shape)
    coeff = (N / 2.0) * amp * np.exp(1j * phases)
    return np.fft.irfft(coeff, n=N, axis=-1)


def primes_between(lo: int, hi: int) -> list[int]:
    """Primes p with lo <= p <= hi."""
    if hi < 2:
        return []
    sieve = np.ones(hi + 1, dtype=bool)
    sieve[:2] = False
    for p in range(2, int(hi**0.5) + 1):
        if sieve[p]:
            sieve[p * p:: p] = False
    return [int(p) for p in np.flatnonzero(sieve) if p >= lo]


@dataclass(frozen=True)
class MultisineDesign:
    """A periodic multisine: period T (s), excited lines k (omega = 2 pi k / T),
    amplitudes (rad/s) and phases (rad)."""

    period_s: float
    lines: tuple[int, ...]
    amplitudes: tuple[float, ...]
    phases: tuple[float, ...]
    crest_factor: float = field(default=float("nan"))

    @property
    def frequencies(self) -> np.ndarray:
        """Excited circular frequencies (rad/s)."""
        return 2 * np.pi * np.asarray(self.lines) / self.period_s

    def to_dict(self) -> dict:
        return {
            "period_s": self.period_s,
            "lines": list(self.lines),
            "omega_radps": self.frequencies.tolist(),
            "amplitude_radps": list(self.amplitudes),
            "phase_rad": list(self.phases),
            "crest_factor": self.crest_factor,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "MultisineDesign":
        return cls(float(d["period_s"]), tuple(int(k) for k in d["lines"]),
                   tuple(float(a) for a in d["amplitude_radps"]),
                   tuple(float(p) for p in d["phase_rad"]), float(d.get("crest_factor", "nan")))


def _lines_sum(amps: np.ndarray, lines: np.ndarray, phases: np.ndarray, N: int) -> np.ndarray:
    coeff = np.zeros(N // 2 + 1, dtype=complex)
    coeff[lines] = (N / 2.0) * amps * np.exp(1j * phases)
    return np.fft.irfft(coeff, n=N)


def design_multisine(
    spectrum: DisturbanceSpectrum, period_s: float, band: tuple[float, float] = (0.01, 1.0),
    lines: str = "prime", dt: float = DEFAULT_DT, iterations: int = 60,
) -> MultisineDesign:
    """Multisine on multiples of 1/period_s inside ``band`` (rad/s), shaped by ``spectrum``.

    ``lines``: "prime" (prime multiples) or "all" (every line). Each line gets the
    spectrum's power over its share of the band (midpoints between neighbours), so
    the variance equals the spectrum's integral over the band. Phases start from
    Schroeder's formula and are improved by clipping the peaks and restoring the
    amplitudes (``iterations`` times); the lowest crest factor seen is kept.
    """
    lo, hi = band
    if not (0 < lo < hi and math.isfinite(hi)):
        raise spectra.SpectrumError(f"empty frequency band {band!r} rad/s")
    base = 2 * np.pi / period_s
    k_lo, k_hi = max(1, math.ceil(lo / base - 1e-9)), math.floor(hi / base + 1e-9)
    if lines == "prime":
        ks = np.array(primes_between(k_lo, k_hi), dtype=int)
    elif lines == "all":
        ks = np.arange(k_lo, k_hi + 1)
    else:
        raise spectra.SpectrumError(f"lines must be 'prime' or 'all', got {lines!r}")
    if ks.size < 2:
        raise spectra.SpectrumError(
            f"band {band!r} rad/s holds fewer than two lines of 1/{period_s:g} Hz")
    edges = np.concatenate([[lo / base], (ks[1:] + ks[:-1]) / 2.0, [hi / base]]) * base
    power = spectrum.band_powers(edges)
    amps = np.sqrt(2.0 * np.maximum(power, 0.0))
    if not np.any(amps > 0):
        raise spectra.SpectrumError("the disturbance spectrum has no power in the band (calm sea?)")
    p = amps**2 / np.sum(amps**2)
    phases = -np.pi * np.cumsum(np.cumsum(p)) * 2  # Schroeder: -2 pi sum_{l<k} (k - l) p_l
    N = int(round(period_s / dt))
    best_cf, best = np.inf, phases
    for _ in range(iterations):
        x = _lines_sum(amps, ks, phases, N)
        rms = math.sqrt(np.mean(x**2))
        cf = float(np.max(np.abs(x)) / rms)
        if cf < best_cf:
            best_cf, best = cf, phases.copy()
        clip = 0.9 * np.max(np.abs(x))
        X = np.fft.rfft(np.clip(x, -clip, clip))
        phases = np.angle(X[ks])
    return MultisineDesign(float(period_s), tuple(int(k) for k in ks), tuple(amps.tolist()),
                           tuple(float(v) for v in np.mod(best, 2 * np.pi)), best_cf)


def multisine_series(design: MultisineDesign, duration_s: float, dt: float,
                     start_s: float = 0.0) -> np.ndarray:
    """The multisine at t = start_s + k dt, k = 0..N-1 (periodic with design.period_s).

    With ``start_s`` = -run_in the analysis window [0, period) is one exact period.
    """
    N = _check_timing(duration_s, dt)
    t = start_s + np.arange(N) * dt
    w = design.frequencies[:, None]
    a = np.asarray(design.amplitudes)[:, None]
    ph = np.asarray(design.phases)[:, None]
    return np.sum(a * np.cos(w * t[None, :] + ph), axis=0)
