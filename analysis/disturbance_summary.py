"""Summary and figure of a trial's yaw-rate disturbance: target spectrum (4.19)
against the Welch estimate of the generated series."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shiphandling.sim.core import DEFAULT_DT
from shiphandling.sim.disturbance import DisturbanceSpectrum, random_phase_series, yaw_disturbance_spectrum
from shiphandling.sim.sea import SeaState
from shiphandling.sim.ship import ShipParams
from shiphandling.sim.units import DEG

from .helmsman.cross_spectra import psd
from .report.plotting import pyplot, save_figure

__all__ = ["DisturbanceSummary", "summarize_disturbance", "plot_disturbance"]


@dataclass(frozen=True)
class DisturbanceSummary:
    ship: str
    sea: str
    seed: int
    duration_s: float
    dt: float
    spectrum: DisturbanceSpectrum
    series: np.ndarray

    def to_dict(self) -> dict:
        s = self.spectrum
        peaks = s.peaks()
        lo, hi = s.power_band() if s.variance() > 0 else (None, None)
        return {
            "ship": self.ship,
            "sea": self.sea,
            "seed": self.seed,
            "duration_s": self.duration_s,
            "dt_s": self.dt,
            "rms_degps": float(np.std(self.series)) / DEG,
            "target_rms_degps": np.sqrt(s.variance()) / DEG,
            "target_rms_wind_degps": np.sqrt(s.variance("wind")) / DEG,
            "target_rms_wave_degps": np.sqrt(s.variance("wave")) / DEG,
            "peak_wind_radps": peaks["wind"],
            "peak_wave_radps": peaks["wave"],
            "peak_total_radps": peaks["total"],
            "band95_radps": [lo, hi],
            "apparent_wind_mps": s.apparent_wind_mps,
            "apparent_wind_dir_deg": s.apparent_wind_dir_deg,
            "equivalent_rudder_f_deg": s.equivalent_rudder_f_deg,
        }


def summarize_disturbance(ship: ShipParams, sea: SeaState, duration_s: float = 1200.0,
                          dt: float = DEFAULT_DT, seed: int = 0) -> DisturbanceSummary:
    """Target spectrum and one seeded series for ``ship`` in ``sea``."""
    spectrum = yaw_disturbance_spectrum(ship, sea)
    series = random_phase_series(spectrum, duration_s, dt, np.random.default_rng(seed))
    return DisturbanceSummary(ship.name, sea.name, seed, duration_s, dt, spectrum, series)


def plot_disturbance(summary: DisturbanceSummary, path: Path | None = None):
    """PNG: target spectrum (wind, wave, total) and the Welch estimate of the series."""
    s = summary.spectrum
    scale = 1 / DEG**2  # (deg/s)^2 s
    fig, ax = pyplot().subplots(figsize=(8, 4.8), dpi=110)
    m = s.omega > 0
    ax.loglog(s.omega[m], s.total[m] * scale, color="k", lw=2, label="target (4.19)")
    if np.any(s.wind > 0):
        ax.loglog(s.omega[m], s.wind[m] * scale, color="tab:blue", lw=1, ls="--", label="wind part")
    if np.any(s.wave > 0):
        ax.loglog(s.omega[m], s.wave[m] * scale, color="tab:green", lw=1, ls="--", label="wave part")
    if np.std(summary.series) > 0:
        w, P = psd(summary.series, summary.dt)
        ax.loglog(w[1:], P[1:] * scale, color="tab:red", lw=1, alpha=0.8,
                  label=f"Welch estimate ({summary.duration_s:.0f} s, seed {summary.seed})")
    peak = np.max(s.total) * scale
    ax.set_ylim(peak * 1e-6 if peak > 0 else 1e-9, peak * 5 if peak > 0 else 1)
    ax.set_xlim(1e-3, 10)
    ax.set_xlabel("encounter frequency omega (rad/s)")
    ax.set_ylabel("yaw-rate disturbance spectrum ((deg/s)^2 s)")
    d = summary.to_dict()
    ax.set_title(f"{summary.ship} in '{summary.sea}': rms {d['rms_degps']:.3f} deg/s "
                 f"(target {d['target_rms_degps']:.3f})")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize=9)
    return save_figure(fig, path)
