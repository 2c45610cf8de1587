"""Ship + steering gear + compass as python-control transfer functions, and the
per-ship summary (indices, loop width, theta_c) that ``main.py ships`` prints.

Transfer functions (Hasegawa 1982, ch. 2.2)::

    G_S(s) = psi / delta  = K (1 + T3 s) / (s (1 + T1 s)(1 + T2 s))     (2.1)
    G_G(s) = delta / delta* = 1 / (1 + TE s)                            (2.2)

The phase compensation angle theta_c (ch. 2.4.1) is the maximum phase of
G_G G_S over the helmsman's band plus 180 deg: the least phase lead a controller
must add to stabilise the loop. Negative theta_c means the controller must add
|theta_c| of lead; positive means the ship plus gear already has less than
180 deg of lag somewhere in the band (proportional control suffices).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from shiphandling.sim.frequency import HELMSMAN_BAND, PhaseCompensation, phase_compensation, plant_phase
from shiphandling.sim.ship import ShipParams, loop_width
from shiphandling.sim.units import DEG

if TYPE_CHECKING:                 # python-control is imported where a transfer function is made
    import control

__all__ = [
    "ship_tf",
    "gear_tf",
    "plant_tf",
    "plant_phase",
    "PhaseCompensation",
    "phase_compensation",
    "ship_summary",
]

def _ship_den(ship: ShipParams) -> np.ndarray:
    return np.polymul(np.polymul([ship.T1, 1.0], [ship.T2, 1.0]), [1.0, 0.0])


def ship_tf(ship: ShipParams) -> "control.TransferFunction":
    """G_S(s) of (2.1), heading over rudder, with the compass integrator
    (signals ``delta`` -> ``psi``, rad)."""
    import control

    return control.tf([ship.K * ship.T3, ship.K], _ship_den(ship), inputs="delta",
                      outputs="psi", name=f"ship {ship.name}")


def gear_tf(ship: ShipParams) -> "control.TransferFunction":
    """G_G(s) of (2.2) with the running pump units (TE / pumps)
    (signals ``delta_cmd`` -> ``delta``, rad)."""
    import control

    return control.tf([1.0], [ship.TE_eff, 1.0], inputs="delta_cmd", outputs="delta",
                      name=f"gear {ship.name}")


def plant_tf(ship: ShipParams) -> "control.TransferFunction":
    """G_G G_S: heading over commanded rudder (``delta_cmd`` -> ``psi``)."""
    import control

    return control.tf([ship.K * ship.T3, ship.K], np.polymul(_ship_den(ship), [ship.TE_eff, 1.0]),
                      inputs="delta_cmd", outputs="psi", name=f"ship+gear {ship.name}")


def ship_summary(ship: ShipParams, band: float = HELMSMAN_BAND) -> dict:
    """The row ``main.py ships`` prints: indices, loop width and theta_c."""
    pc = phase_compensation(ship, band)
    return {
        "name": ship.name,
        "K": ship.K,
        "T1": ship.T1,
        "T2": ship.T2,
        "T3": ship.T3,
        "alpha": ship.alpha,
        "TE": ship.TE_eff,
        "L": ship.L,
        "V": ship.V,
        "L_over_V": ship.L_over_V,
        "V_disturbance": ship.V_disturbance,
        "TE_one_pump": ship.TE,
        "rate_max_degps": ship.rate_max_eff / DEG,
        "rate_max_one_pump_degps": ship.rate_max / DEG,
        "rudder_max_deg": ship.rudder_max / DEG,
        "pumps": ship.pumps,
        "loop_width_deg": loop_width(ship.K, ship.alpha) / DEG,
        **pc.to_dict(),
    }
