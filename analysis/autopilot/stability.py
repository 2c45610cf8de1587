"""Stability of the PD course-keeping loop: Hurwitz conditions (Appendix IV), the
boundary (AIV.19), closed-loop poles, and phase-margin / crossover maps (Fig. 4.39).

Characteristic equation (AIV.5)-(AIV.6) (the seed prints (1 + TE s) for the second
factor of (AIV.5); its coefficients C, D, E show that (1 + T3 s) is meant):

    A s^4 + B s^3 + C s^2 + D s + E = 0,
    A = T1 T2 TE, B = T1 T2 + T1 TE + T2 TE, C = T1 + T2 + TE + Kp K T3 TD,
    D = 1 + Kp K (T3 + TD), E = Kp K.

Stable iff all coefficients share A's sign and the Hurwitz determinants of the
normalised polynomial are positive: D2 = B C - A D and D3 = B C D - A D^2 - B^2 E
(times the sign), (AIV.13)-(AIV.16).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shiphandling.sim.frequency import plant_phase, plant_response
from shiphandling.sim.ship import ShipParams
from shiphandling.sim.units import DEG

__all__ = ["characteristic", "hurwitz_stable", "hurwitz_margin", "td_boundary",
           "closed_loop_poles", "MarginMap", "margin_map"]


def characteristic(Kp, TD, ship: ShipParams):
    """Coefficients (A, B, C, D, E) of (AIV.6), broadcast over Kp, TD."""
    K, T1, T2, T3, TE = ship.K, ship.T1, ship.T2, ship.T3, ship.TE_eff
    Kp = np.asarray(Kp, float)
    TD = np.asarray(TD, float)
    A = np.full(np.broadcast(Kp, TD).shape, T1 * T2 * TE)
    B = np.full_like(A, T1 * T2 + T1 * TE + T2 * TE)
    C = T1 + T2 + TE + Kp * K * T3 * TD
    D = 1 + Kp * K * (T3 + TD)
    E = Kp * K + 0 * TD
    return A, B, C + 0 * A, D + 0 * A, E + 0 * A


def hurwitz_margin(Kp, TD, ship: ShipParams) -> np.ndarray:
    """The smallest normalised Hurwitz quantity (coefficients and D2, D3 over A);
    > 0 stable, < 0 unstable, 0 on the boundary."""
    A, B, C, D, E = characteristic(Kp, TD, ship)
    a3, a2, a1, a0 = B / A, C / A, D / A, E / A
    d2 = a3 * a2 - a1
    d3 = a3 * a2 * a1 - a1**2 - a3**2 * a0
    return np.minimum.reduce([a3, a2, a1, a0, d2, d3])


def hurwitz_stable(Kp, TD, ship: ShipParams) -> np.ndarray:
    return hurwitz_margin(Kp, TD, ship) > 0


def td_boundary(Kp, ship: ShipParams) -> np.ndarray:
    """Smallest TD (s) for stability at gain Kp by (AIV.19), for a course-unstable
    ship (K < 0, T1 < 0); (AIV.17)-(AIV.18) are implied for TD >= 0 (the seed)."""
    K, T1, T2, T3, TE = ship.K, ship.T1, ship.T2, ship.T3, ship.TE_eff
    A = T1 * T2 * TE
    B = T1 * T2 + T1 * TE + T2 * TE
    Cp = T1 + T2 + TE
    q1 = A - B * T3
    q2 = 2 * A * T3 - B * T3**2
    q3 = 2 * A - B * Cp - B * T3
    q4 = A * T3**2
    q5 = 2 * A * T3 + B**2 - B * Cp * T3
    q6 = A - B * Cp
    x = -np.asarray(Kp, float) * K
    q7 = (q2 * x - q3) ** 2 - 4 * q1 * (q4 * x**2 - q5 * x + q6)
    return ((q3 - q2 * x) + np.sqrt(np.maximum(q7, 0))) / (2 * q1 * x)


def closed_loop_poles(Kp: float, TD: float, ship: ShipParams) -> np.ndarray:
    A, B, C, D, E = (float(v) for v in characteristic(Kp, TD, ship))
    return np.roots([A, B, C, D, E])


@dataclass(frozen=True)
class MarginMap:
    """Phase margin (deg) and gain-crossover frequency (rad/s) over a (Kp, TD) grid."""

    Kp: np.ndarray
    TD: np.ndarray
    phase_margin_deg: np.ndarray
    crossover_rad_s: np.ndarray


def margin_map(Kp, TD, ship: ShipParams, omega=None) -> MarginMap:
    """Phase margin of L = Kp (1 + j w TD) G_G G_S at its first downward |L| = 1
    crossing, vectorised over the grid (log-log interpolation between frequencies)."""
    w = np.geomspace(1e-3, 10, 2000) if omega is None else np.asarray(omega)
    Kp, TD = np.broadcast_arrays(np.asarray(Kp, float), np.asarray(TD, float))
    P = plant_response(ship, w)
    ph_p = plant_phase(ship, w)
    lm = np.log(Kp[..., None] * np.abs(1 + 1j * w * TD[..., None]) * np.abs(P))
    ph = np.arctan(w * TD[..., None]) + ph_p
    cross = (lm[..., :-1] >= 0) & (lm[..., 1:] < 0)
    has = cross.any(axis=-1)
    k = np.argmax(cross, axis=-1)
    take = lambda a, i: np.take_along_axis(a, i[..., None], axis=-1)[..., 0]  # noqa: E731
    l0, l1 = take(lm, k), take(lm, k + 1)
    f = l0 / (l0 - l1)
    lw = np.log(w)
    wc = np.exp(lw[k] + f * (lw[k + 1] - lw[k]))
    phc = take(ph, k) + f * (take(ph, k + 1) - take(ph, k))
    return MarginMap(Kp, TD, np.where(has, (phc + np.pi) / DEG, np.nan), np.where(has, wc, np.nan))
