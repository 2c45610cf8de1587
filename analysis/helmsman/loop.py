"""Loop measures of a helmsman + ship loop (ch. 2.3.2, conclusion (1) of ch. 2.6).

The open loop is L(j omega) = G_H(j omega) G_G(j omega) G_S(j omega): the measured
describing function times the modelled steering gear and ship (2.1)-(2.2). Its
gain-crossover frequency omega_c is where |L| = 1 (the first downward crossing in
the analysed band), the phase margin is 180 deg plus the continuous phase of L
there, and the helmsman's lead is the phase of G_H at omega_c. On a measured
estimate all three come from quadratics in log omega fitted to the
``LOCAL_BINS`` bins either side of the crossing (a smooth local model: measured
over 20 seeds it halves the spread of the margin against straight-line
interpolation between the two nearest bins), and their confidence intervals from
the band: the extremes over every G_H inside the confidence discs shifted the same
way, G (1 + (r/|G|) e^(j phi)), phi around the circle.
The ship's required lead at omega_c is compared with its minimum, -theta_c at
omega_theta_c: the seed's finding is that helmsmen put omega_c where the required
lead is smallest.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from shiphandling.sim.frequency import phase_compensation, plant_phase, plant_response
from shiphandling.sim.ship import ShipParams
from shiphandling.sim.units import DEG

from .describing_function import DescribingFunction

__all__ = ["LoopMeasures", "loop_measures", "crossover", "MIN_LEAD_TOLERANCE_DEG", "LOCAL_BINS",
           "with_local_estimate", "gain_resolved_at_crossover"]

LOCAL_BINS = 3
"""Bins either side of the crossing that the local quadratics are fitted to."""

RESOLVED_LOG_GAIN = float(np.log(10) / 20)
"""1 dB in ln|L|: the local model resolves the crossover when |L| across its interval
stays within this of 1, the +-1 dB of the band's resolved bins
(describing_function.PRECISE_RELATIVE_RADIUS)."""

MIN_LEAD_TOLERANCE_DEG = 5.0
"""Crossover counts as 'at the minimum-lead frequency' when the ship's required lead
there exceeds its minimum by less than this."""


def crossover(omega: np.ndarray, mag: np.ndarray, phase: np.ndarray, *more, local: int = 0):
    """(omega_c, phase at omega_c, *more at omega_c) of the first downward |L| = 1
    crossing, or nans.

    ``local`` = 0: log-log interpolation of the magnitude between the two bins around
    the crossing, linear interpolation of ``phase`` (rad, continuous) and of each
    array in ``more`` in log omega. ``local`` = k > 0: quadratics in log omega
    fitted to the k bins either side (log magnitude, phase, each of ``more``), the
    crossing the root of the magnitude's nearest the interpolated one.
    """
    lm = np.log(np.asarray(mag, float))
    lw = np.log(np.asarray(omega, float))
    idx = np.flatnonzero((lm[:-1] >= 0) & (lm[1:] < 0))
    if idx.size == 0:
        return (float("nan"),) * (2 + len(more))
    k = int(idx[0])
    f = lm[k] / (lm[k] - lm[k + 1])
    x = lw[k] + f * (lw[k + 1] - lw[k])
    series = (phase,) + more
    lo, hi = max(0, k - local + 1), min(lw.size, k + local + 1)
    if local and hi - lo >= 4:
        u = lw[lo:hi] - lw[k]
        roots = np.roots(np.polyfit(u, lm[lo:hi], 2))
        roots = roots[np.isreal(roots)].real
        near = roots[np.abs(roots - (x - lw[k])) < (lw[hi - 1] - lw[lo])] if roots.size else roots
        if near.size:
            xr = float(near[np.argmin(np.abs(near - (x - lw[k])))])
            return (float(np.exp(lw[k] + xr)),
                    *(float(np.polyval(np.polyfit(u, np.asarray(p, float)[lo:hi], 2), xr))
                      for p in series))
    return (float(np.exp(x)),
            *(float(p[k] + f * (p[k + 1] - p[k])) for p in map(np.asarray, series)))


@dataclass(frozen=True)
class LoopMeasures:
    """Loop measures and their confidence intervals ([lo, hi], None when no crossover);
    ``crossover_position``: "inside" the band, "below" it (|L| < 1 at its lowest
    bin), "above" it (|L| > 1 at its highest), or "edge" (within one bin of an end);
    ``crossover_resolved``: |L| around the crossing is resolved to +-1 dB (the band's
    bins there, or the local model's crossover interval: :func:`with_local_estimate`)."""

    crossover_rad_s: float
    phase_margin_deg: float
    helmsman_lead_deg: float
    required_lead_at_crossover_deg: float
    theta_c_deg: float
    omega_theta_c: float
    crossover_at_min_lead: bool | None
    crossover_ci_rad_s: tuple | None = None
    phase_margin_ci_deg: tuple | None = None
    helmsman_lead_ci_deg: tuple | None = None
    crossover_position: str = "inside"
    crossover_resolved: bool | None = None
    estimator: str = "band"
    """Where omega_c, margin, lead and their intervals come from: "band" (the
    describing function's bins, intervals from its confidence band) or "local" (the
    local polynomial model of analysis.helmsman.local_loop)."""
    loop_slope: float | None = None
    """d log|L| / d log omega at the crossing (local estimate only)."""

    def to_dict(self) -> dict:
        return asdict(self)


def _measures(w, G, ph_h, plant_mag, plant_ph):
    """(omega_c, phase margin deg, lead deg) of G_H = G on the grid w."""
    wc, ph_c, lead = crossover(w, np.abs(G) * plant_mag, ph_h + plant_ph, ph_h, local=LOCAL_BINS)
    return wc, (ph_c + np.pi) / DEG, lead / DEG


def _position(w, L_mag, wc) -> str:
    if not np.isfinite(wc):
        return "below" if L_mag[0] < 1 else ("above" if np.all(L_mag >= 1) else "inside")
    return "edge" if wc <= w[min(1, w.size - 1)] or wc >= w[max(w.size - 2, 0)] else "inside"


def _band_extremes(df, m, plant_mag, plant_ph, n_angles: int = 24):
    """[lo, hi] of (omega_c, margin, lead) over G (1 + rho e^(j phi)), rho = r/|G|."""
    rho = np.clip(df.radius[m] / np.abs(df.G[m]), 0.0, 0.95)
    rho = np.where(np.isfinite(rho), rho, 0.95)
    out = []
    for phi in np.linspace(0, 2 * np.pi, n_angles, endpoint=False):
        factor = 1 + rho * np.exp(1j * phi)
        G = df.G[m] * factor
        out.append(_measures(df.omega[m], G, df.phase[m] + np.angle(factor), plant_mag, plant_ph))
    arr = np.array(out)
    if not np.all(np.isfinite(arr)):
        return None, None, None
    return tuple((float(a.min()), float(a.max())) for a in arr.T)


def loop_measures(df: DescribingFunction, ship: ShipParams) -> LoopMeasures:
    """Crossover, phase margin and helmsman lead of G_H (measured) x G_G G_S (model),
    with their intervals from the band."""
    m = df.in_band()
    w = df.omega[m]
    plant_mag, plant_ph = np.abs(plant_response(ship, w)), plant_phase(ship, w)
    wc, pm, lead = _measures(w, df.G[m], df.phase[m], plant_mag, plant_ph)
    pc = phase_compensation(ship)
    where = _position(w, np.abs(df.G[m]) * plant_mag, wc)
    if not np.isfinite(wc):
        return LoopMeasures(float("nan"), float("nan"), float("nan"), float("nan"),
                            pc.theta_c / DEG, pc.omega, None, crossover_position=where)
    ci_w, ci_pm, ci_lead = _band_extremes(df, m, plant_mag, plant_ph)
    k = int(np.searchsorted(w, wc))
    near = df.resolved[m][max(k - 1, 0):k + 1]
    required, at_min = _required_lead(ship, wc, pc.theta_c / DEG)
    return LoopMeasures(wc, pm, lead, required, pc.theta_c / DEG, pc.omega, at_min, ci_w,
                        ci_pm, ci_lead, where, bool(near.size and near.all()))


def _required_lead(ship: ShipParams, wc: float, theta_c_deg: float) -> tuple[float, bool]:
    """(the lead the ship needs at omega_c, deg; is it within MIN_LEAD_TOLERANCE_DEG of
    its minimum -theta_c?)."""
    required = -(float(plant_phase(ship, wc)) + np.pi) / DEG
    return required, bool(required + theta_c_deg < MIN_LEAD_TOLERANCE_DEG)


def gain_resolved_at_crossover(crossover_ci_rad_s, crossover_rad_s: float,
                               loop_slope: float | None) -> bool | None:
    """Is |L| at the crossover known to +-1 dB (``RESOLVED_LOG_GAIN``), read from the local
    model's crossover interval? A crossing known to within d log omega on a loop of slope
    s = d log|L| / d log omega puts |L| within s d log omega of 1 there, so the gain is
    resolved when |s| times the interval's wider side in log omega is at most
    ``RESOLVED_LOG_GAIN``; None without an interval or a slope."""
    if crossover_ci_rad_s is None or loop_slope is None or not np.isfinite(loop_slope):
        return None
    lo, hi = crossover_ci_rad_s
    if not (0 < lo <= crossover_rad_s <= hi):
        return False
    wider = max(np.log(hi / crossover_rad_s), np.log(crossover_rad_s / lo))
    return bool(abs(loop_slope) * wider <= RESOLVED_LOG_GAIN)


def with_local_estimate(loop: LoopMeasures, local, ship: ShipParams) -> LoopMeasures:
    """``loop`` with omega_c, margin, lead and their intervals from an identified
    local estimate (analysis.helmsman.local_loop.LocalLoop), and ``crossover_resolved``
    from its interval (:func:`gain_resolved_at_crossover`; the band's bins when the
    local model gives none); the band's position stays."""
    req, at_min = _required_lead(ship, local.crossover_rad_s, loop.theta_c_deg)
    resolved = gain_resolved_at_crossover(local.crossover_ci_rad_s, local.crossover_rad_s,
                                          local.loop_slope)
    return replace(loop, crossover_rad_s=local.crossover_rad_s,
                   phase_margin_deg=local.phase_margin_deg,
                   helmsman_lead_deg=local.helmsman_lead_deg,
                   required_lead_at_crossover_deg=req, crossover_at_min_lead=at_min,
                   crossover_ci_rad_s=local.crossover_ci_rad_s,
                   phase_margin_ci_deg=local.phase_margin_ci_deg,
                   helmsman_lead_ci_deg=local.helmsman_lead_ci_deg,
                   estimator="local", loop_slope=local.loop_slope,
                   crossover_resolved=loop.crossover_resolved if resolved is None else resolved)
