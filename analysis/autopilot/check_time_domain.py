"""Time-domain check of the frequency-response method (ch. 4, item 5 of the issue):
the same linear PD loop simulated with the core (sim.core.BatchSimulation), many
seeded trials at once, mean squares compared with analysis.autopilot.

Linear: alpha = 0 and a rate limit that never binds. r'_M is obtained by
superposition: the loop is run a second time with only the disturbance lines below
the wave cutoff (same phases), and its observed rate is r_M.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from shiphandling.sim.core import DEFAULT_DT, BatchSimulation
from shiphandling.sim.disturbance import DisturbanceSpectrum, random_phase_series
from shiphandling.sim.ship import ShipParams

from .power_loss import WAVE_CUTOFF

__all__ = ["simulate_mean_squares", "linearised"]


def linearised(ship: ShipParams) -> ShipParams:
    return replace(ship, alpha=0.0, rate_max=10.0, rudder_max=1.5)


def _run(ship, Kp, TD, dist, dt):
    n, steps = dist.shape
    sim = BatchSimulation(ship, n, dt)
    psi2 = np.zeros(n)
    d2 = np.zeros(n)
    r2 = np.zeros(n)
    s = sim.state
    skip = int(steps * 0.1)                                    # transient
    for k in range(steps):
        rate = s.r + dist[:, k] if k else np.zeros(n)
        cmd = -Kp * (s.psi + TD * (s.r + dist[:, k]))
        if k >= skip:
            psi2 += s.psi**2
            d2 += s.delta**2
            r2 += rate**2
        s = sim.step(cmd, dist[:, k])
    m = steps - skip
    return psi2 / m, d2 / m, r2 / m


def simulate_mean_squares(ship: ShipParams, spectrum: DisturbanceSpectrum, Kp: float, TD: float,
                          duration_s: float = 7200.0, n_trials: int = 8, dt: float = DEFAULT_DT,
                          seed: int = 0, wave_cutoff: float = WAVE_CUTOFF):
    """Mean squares (psi^2, delta^2, r'_M^2) from ``n_trials`` simulated trials (averaged)."""
    lin = linearised(ship)
    rng_seed = np.random.SeedSequence(seed)
    full = random_phase_series(spectrum, duration_s, dt, np.random.default_rng(rng_seed),
                               n_series=n_trials)
    low_spec = replace(spectrum, wind=np.where(spectrum.omega < wave_cutoff, spectrum.wind, 0.0),
                       wave=np.where(spectrum.omega < wave_cutoff, spectrum.wave, 0.0))
    low = random_phase_series(low_spec, duration_s, dt, np.random.default_rng(rng_seed),
                              n_series=n_trials)
    psi2, d2, _ = _run(lin, Kp, TD, full, dt)
    _, _, r2 = _run(lin, Kp, TD, low, dt)
    return float(np.mean(psi2)), float(np.mean(d2)), float(np.mean(r2)) * ship.L_over_V**2
