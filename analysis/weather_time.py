"""Time-domain check of the weather-adjust analysis (ch. 5.3): the PD autopilot with a
weather-adjust element in the loop, simulated with the core on a ship without the cubic
term (as the seed does), rate-limited gear kept; the self-excited oscillation's
amplitude ratio from (5.28), X = Kp sqrt(2 (psi^2 + TD^2 psi_dot^2)) / a, and its
frequency from the heading's zero crossings, over the last part of a long run."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from sim.core import BatchSimulation
from sim.ship import DEG, ShipParams
from sim.weather_adjust import make_weather_adjust

__all__ = ["simulate_oscillation"]


def simulate_oscillation(ship: ShipParams, kind: str, a: float, Kp: float, TD,
                         duration_s: float = 4000.0, dt: float = 0.05, n: float = 0.1,
                         disturbance: np.ndarray | None = None) -> dict:
    """Amplitude ratio and frequency of the oscillation for each TD (array), no
    disturbance unless ``disturbance`` (n_trials, n_steps) is given (rad/s)."""
    TD = np.atleast_1d(np.asarray(TD, float))
    lin = replace(ship, alpha=0.0)
    sim = BatchSimulation(lin, TD.size, dt, psi0=2 * a / max(Kp, 1e-9))
    element = make_weather_adjust(kind, a, n)
    steps = int(duration_s / dt)
    keep = steps // 2
    psi_hist = np.empty((TD.size, steps - keep))
    rate_hist = np.empty_like(psi_hist)
    s = sim.state
    for k in range(steps):
        d = 0.0 if disturbance is None else disturbance[:, k]
        rate = s.r + d
        cmd = element(-Kp * (s.psi + TD * rate))
        if k >= keep:
            psi_hist[:, k - keep] = s.psi
            rate_hist[:, k - keep] = rate
        s = sim.step(cmd, d)
    psi2 = np.mean(psi_hist**2, axis=1)
    r2 = np.mean(rate_hist**2, axis=1)
    X = Kp * np.sqrt(2 * (psi2 + TD**2 * r2))
    omega = np.full(TD.size, np.nan)
    for i in range(TD.size):
        p = psi_hist[i] - psi_hist[i].mean()
        z = np.flatnonzero((p[:-1] < 0) & (p[1:] >= 0))
        if z.size >= 3:
            omega[i] = 2 * np.pi / (np.mean(np.diff(z)) * dt)
    return {"TD": TD, "x0": X / a, "omega0": omega, "psi_rms_deg": np.sqrt(psi2) / DEG,
            "oscillates": X / a > 1.0 + 1e-3}
