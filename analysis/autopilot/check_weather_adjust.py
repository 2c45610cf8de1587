"""Time-domain check of the weather-adjust analysis (ch. 5.3): the PD autopilot with a
weather-adjust element in the loop, simulated with the core on a ship without the cubic
term (as the seed does), rate-limited gear kept; the self-excited oscillation's
amplitude ratio from (5.28), X = Kp sqrt(2 (psi^2 + TD^2 psi_dot^2)) / a, and its
frequency from the heading's zero crossings, over the last part of a long run."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from shiphandling.sim.core import DEFAULT_DT, BatchSimulation
from shiphandling.sim.ship import ShipParams
from shiphandling.sim.units import DEG
from shiphandling.sim.weather_adjust import make_weather_adjust

__all__ = ["simulate_oscillation"]


def simulate_oscillation(ship: ShipParams, kind: str, a: float, Kp: float, TD,
                         duration_s: float = 4000.0, dt: float = DEFAULT_DT, n: float = 0.1,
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


def simulate_loop_mean_squares(ship: ShipParams, kind: str | None, a: float, Kp: float, TD: float,
                               disturbance: np.ndarray, dt: float = DEFAULT_DT, n: float = 0.1,
                               rate_limited: bool = False) -> dict:
    """Mean squares of psi, delta and r' = r L/V (full observed rate, as the seed's ch. 5
    simulations use) for the PD loop with (``kind``) or without (None) a weather adjust,
    over trials ``disturbance`` (n_trials, n_steps) of yaw-rate input (rad/s); the first
    10% of each run is discarded. Also returns the psi history of trial 0. The gear's
    rate limit is lifted unless ``rate_limited`` (with waves it saturates and the linear
    reference itself stops being linear)."""
    lin = replace(ship, alpha=0.0) if rate_limited else replace(ship, alpha=0.0, rate_max=10.0,
                                                                  rudder_max=1.5)
    trials, steps = disturbance.shape
    sim = BatchSimulation(lin, trials, dt)
    element = make_weather_adjust(kind, a, n) if kind else None
    skip = steps // 10
    acc = np.zeros((3, trials))
    psi0 = np.empty(steps - skip)
    s = sim.state
    for k in range(steps):
        d = disturbance[:, k]
        rate = s.r + d
        u = -Kp * (s.psi + TD * rate)
        cmd = element(u) if element is not None else u
        if k >= skip:
            acc += np.stack([s.psi**2, s.delta**2, rate**2])
            psi0[k - skip] = s.psi[0]
        s = sim.step(cmd, d)
    acc /= steps - skip
    return {"psi2": float(acc[0].mean()), "delta2": float(acc[1].mean()),
            "r2": float(acc[2].mean()) * ship.L_over_V**2, "psi_history": psi0}


def interference_corrected(ms_both: float, ms_linear: float, ms_linear_at_w0: float,
                           ms_osc: float, high_freq: float = 0.0, iterate: bool = False,
                           tol: float = 1e-12, max_iter: int = 100) -> float:
    """Oscillation part of a mean square with the interference term removed:
    (5.36) x^_+0 = x_+0 - x_+ - 2 sqrt(x_+(w0) x_0), or with waves (5.40) (also subtract
    the reduced high-frequency part ``high_freq``), iterated as (5.41) when ``iterate``
    (the oscillation term then uses the corrected value itself)."""
    est = ms_osc
    for _ in range(max_iter if iterate else 1):
        new = ms_both - ms_linear - high_freq - 2 * np.sqrt(max(ms_linear_at_w0, 0.0) * max(est, 0.0))
        if not iterate or abs(new - est) < tol:
            return float(new)
        est = new
    return float(est)
