"""Frequency response of ship + steering gear + compass, and the phase
compensation angle theta_c (Hasegawa 1982, ch. 2.2 and 2.4.1). numpy/scipy only.

Transfer functions::

    G_S(s) = psi / delta  = K (1 + T3 s) / (s (1 + T1 s)(1 + T2 s))     (2.1)
    G_G(s) = delta / delta* = 1 / (1 + TE s)                            (2.2)

The phase compensation angle theta_c is the maximum phase of G_G G_S over the
helmsman's band plus 180 deg: the least phase lead a controller must add to
stabilise the loop. Negative theta_c means the controller must add |theta_c| of
lead; positive means the ship plus gear already has less than 180 deg of lag
somewhere in the band (proportional control suffices).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .bounded_search import minimize_bounded
from .ship import ShipParams
from .units import DEG

__all__ = ["HELMSMAN_BAND", "plant_response", "plant_phase", "PhaseCompensation",
           "phase_compensation"]

HELMSMAN_BAND = 0.4
"""Upper end (rad/s) of the band where a helmsman can supply lead (ch. 2.6 (2))."""


def plant_response(ship: ShipParams, omega, *, gear: bool = True) -> np.ndarray:
    """G_G G_S (j omega) (or G_S alone), heading over commanded rudder, complex."""
    s = 1j * np.asarray(omega, dtype=float)
    g = ship.K * (1 + ship.T3 * s) / (s * (1 + ship.T1 * s) * (1 + ship.T2 * s))
    return g / (1 + ship.TE_eff * s) if gear else g


def plant_phase(ship: ShipParams, omega, *, gear: bool = True) -> np.ndarray:
    """Continuous (unwrapped) phase of G_G G_S (or G_S alone) in rad at ``omega`` rad/s.

    Summed factor by factor, so that it is continuous from omega -> 0, where an
    unstable ship (K < 0, T1 < 0) starts at -270 deg and a stable one at -90 deg.
    """
    w = np.asarray(omega, dtype=float)
    phase = (0.0 if ship.K > 0 else -np.pi) - np.pi / 2
    phase = phase + np.arctan(w * ship.T3) - np.arctan(w * ship.T1) - np.arctan(w * ship.T2)
    if gear:
        phase = phase - np.arctan(w * ship.TE_eff)
    return phase


@dataclass(frozen=True)
class PhaseCompensation:
    """theta_c (rad) and the frequency (rad/s) where the plant's phase peaks."""

    theta_c: float
    omega: float

    def to_dict(self) -> dict:
        return {"theta_c_deg": self.theta_c / DEG, "omega_theta_c": self.omega}


def phase_compensation(
    ship: ShipParams, band: float = HELMSMAN_BAND, *, n: int = 4000, gear: bool = True
) -> PhaseCompensation:
    """Phase compensation angle theta_c over 0 < omega <= ``band`` (ch. 2.4.1).

    The maximum of the continuous phase of G_G G_S is searched on a log grid from
    band/1000 to band and refined by a bounded scalar search around the best point
    (Brent's, sim.bounded_search: scipy's fminbound steps without importing scipy).
    """
    if not band > 0:
        raise ValueError(f"helmsman band must be > 0 rad/s, got {band!r}")
    grid = np.logspace(np.log10(band) - 3, np.log10(band), n)
    ph = plant_phase(ship, grid, gear=gear)
    k = int(np.argmax(ph))
    w_best, ph_best = grid[k], ph[k]
    if 0 < k < n - 1:
        x, fun = minimize_bounded(lambda w: -plant_phase(ship, w, gear=gear),
                                  grid[k - 1], grid[k + 1], xatol=1e-10)
        if -fun > ph_best:
            w_best, ph_best = float(x), float(-fun)
    return PhaseCompensation(theta_c=float(ph_best + np.pi), omega=float(w_best))


