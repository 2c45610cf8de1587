"""Loop measures of a helmsman + ship loop (ch. 2.3.2, conclusion (1) of ch. 2.6).

The open loop is L(j omega) = G_H(j omega) G_G(j omega) G_S(j omega): the measured
describing function times the modelled steering gear and ship (2.1)-(2.2). Its
gain-crossover frequency omega_c is where |L| = 1 (the first downward crossing in
the analysed band, interpolated in log-log), the phase margin is 180 deg plus the
continuous phase of L there, and the helmsman's lead is the phase of G_H at omega_c.
The ship's required lead at omega_c is compared with its minimum, -theta_c at
omega_theta_c: the seed's finding is that helmsmen put omega_c where the required
lead is smallest.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from sim.frequency import phase_compensation, plant_phase, plant_response
from sim.ship import ShipParams
from sim.units import DEG

from .describing_function import DescribingFunction

__all__ = ["LoopMeasures", "loop_measures", "crossover", "MIN_LEAD_TOLERANCE_DEG"]

MIN_LEAD_TOLERANCE_DEG = 5.0
"""Crossover counts as 'at the minimum-lead frequency' when the ship's required lead
there exceeds its minimum by less than this."""


def crossover(omega: np.ndarray, mag: np.ndarray, phase: np.ndarray):
    """(omega_c, phase at omega_c) of the first downward |L| = 1 crossing, or (nan, nan).

    Log-log interpolation of the magnitude, linear interpolation of the phase in
    log omega. ``phase`` in rad, continuous.
    """
    lm = np.log(np.asarray(mag, float))
    lw = np.log(np.asarray(omega, float))
    idx = np.flatnonzero((lm[:-1] >= 0) & (lm[1:] < 0))
    if idx.size == 0:
        return float("nan"), float("nan")
    k = int(idx[0])
    f = lm[k] / (lm[k] - lm[k + 1])
    wc = float(np.exp(lw[k] + f * (lw[k + 1] - lw[k])))
    ph = float(phase[k] + f * (phase[k + 1] - phase[k]))
    return wc, ph


@dataclass(frozen=True)
class LoopMeasures:
    crossover_rad_s: float
    phase_margin_deg: float
    helmsman_lead_deg: float
    required_lead_at_crossover_deg: float
    theta_c_deg: float
    omega_theta_c: float
    crossover_at_min_lead: bool | None

    def to_dict(self) -> dict:
        return asdict(self)


def loop_measures(df: DescribingFunction, ship: ShipParams) -> LoopMeasures:
    """Crossover, phase margin and helmsman lead of G_H (measured) x G_G G_S (model)."""
    m = df.in_band()
    w = df.omega[m]
    G = df.G[m]
    ph_h = df.phase[m]
    L_mag = np.abs(G) * np.abs(plant_response(ship, w))
    L_phase = ph_h + plant_phase(ship, w)
    wc, ph_c = crossover(w, L_mag, L_phase)
    pc = phase_compensation(ship)
    if not np.isfinite(wc):
        return LoopMeasures(float("nan"), float("nan"), float("nan"), float("nan"),
                            pc.theta_c / DEG, pc.omega, None)
    lead = float(np.interp(np.log(wc), np.log(w), ph_h))
    required = -(float(plant_phase(ship, wc)) + np.pi)
    excess = required / DEG - (-pc.theta_c / DEG)
    return LoopMeasures(wc, (ph_c + np.pi) / DEG, lead / DEG, required / DEG, pc.theta_c / DEG,
                        pc.omega, bool(excess < MIN_LEAD_TOLERANCE_DEG))
