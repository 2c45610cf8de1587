"""The ships of the limits study: the chart's family on an (L/V, loop width) grid.

As the chart of Fig. 2.19 (analysis.helmsman.chart): T2' = 0.35, T3' = 0.60,
TE = 2.5 s, K' from the loop width by the E-series relation of Table 4.1, T1' = 2 K';
here alpha is also set so that the ship has that loop width ((AII.1),
sim.ship.alpha_from_loop_width), because the simulation needs the nonlinear term the
chart's phase does not. Speed V = 7.5 m/s (the A-series of Table 2.2) and L = V L/V;
rudder rate 3 deg/s, rudder limit 35 deg.
"""

from __future__ import annotations

from dataclasses import replace

from shiphandling.analysis.helmsman.chart import k_nd_for_width
from shiphandling.sim.ship import ShipParams, alpha_from_loop_width
from shiphandling.sim.units import DEG

__all__ = ["CHART_SPEED_MPS", "chart_ship", "chart_ships", "DEFAULT_L_OVER_V", "DEFAULT_WIDTHS"]

CHART_SPEED_MPS = 7.5
DEFAULT_L_OVER_V = (5.0, 10.0, 20.0, 40.0)
DEFAULT_WIDTHS = (2.0, 6.0, 10.0, 15.0, 20.0, 25.0)


def chart_ship(L_over_V: float, width_deg: float, T2_nd: float = 0.35, T3_nd: float = 0.60,
               TE: float = 2.5) -> ShipParams:
    """The chart's ship at ``L_over_V`` (s) with loop width ``width_deg`` (deg), named
    ``C<L/V>-<width>`` (``C10-15``)."""
    if not width_deg > 0:
        raise ValueError(f"loop width must be > 0 deg, got {width_deg!r}")
    K_nd = k_nd_for_width(width_deg)
    ship = ShipParams.from_nondimensional(
        f"C{L_over_V:g}-{width_deg:g}", K_nd=K_nd, T1_nd=2 * K_nd, T2_nd=T2_nd, T3_nd=T3_nd,
        alpha_nd_deg=0.0, L_over_V=L_over_V, TE=TE, rate_max=3 * DEG,
        V=CHART_SPEED_MPS, note="limits-study chart ship (Fig. 2.19 family)")
    return replace(ship, alpha=alpha_from_loop_width(ship.K, width_deg * DEG))


def chart_ships(L_over_V=DEFAULT_L_OVER_V, widths=DEFAULT_WIDTHS) -> list[ShipParams]:
    """Every (L/V, width) of the grid, L/V outer."""
    return [chart_ship(float(lv), float(w)) for lv in L_over_V for w in widths]
