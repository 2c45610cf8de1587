"""Plan-view metres to latitude and longitude around a reference point (WGS-84).

The simulator's plan view is a flat north/east frame in metres; near the reference
(lat0, lon0) it maps to the ellipsoid by the local radii of curvature:
meridional M = a (1 - e^2) / (1 - e^2 sin^2 lat0)^1.5 and prime vertical
N = a / (1 - e^2 sin^2 lat0)^0.5, so d lat = north / M and
d lon = east / (N cos lat0) (radians). Over the few hundred metres of a trial the error
is well below a GPS's resolution (metres over kilometres).
"""

from __future__ import annotations

import math

from shiphandling.sim.units import wrap_deg

__all__ = ["WGS84_A", "WGS84_E2", "radii", "plan_to_latlon", "check_origin"]

WGS84_A = 6378137.0
WGS84_E2 = 6.69437999014e-3


def radii(lat0_deg: float) -> tuple[float, float]:
    """(M, N): meridional and prime-vertical radii of curvature (m) at ``lat0_deg``."""
    s = math.sin(math.radians(lat0_deg))
    w = 1.0 - WGS84_E2 * s * s
    return WGS84_A * (1.0 - WGS84_E2) / w**1.5, WGS84_A / math.sqrt(w)


def check_origin(lat0_deg: float, lon0_deg: float) -> tuple[float, float]:
    if not (math.isfinite(lat0_deg) and -85.0 <= lat0_deg <= 85.0):
        raise ValueError(f"reference latitude must be within +-85 deg, got {lat0_deg!r}")
    if not (math.isfinite(lon0_deg) and -180.0 <= lon0_deg <= 180.0):
        raise ValueError(f"reference longitude must be within +-180 deg, got {lon0_deg!r}")
    return float(lat0_deg), float(lon0_deg)


def plan_to_latlon(north_m: float, east_m: float, lat0_deg: float, lon0_deg: float) -> tuple[float, float]:
    """(lat, lon) in degrees of the point ``north_m``, ``east_m`` from the reference."""
    M, N = radii(lat0_deg)
    lat = lat0_deg + math.degrees(north_m / M)
    lon = lon0_deg + math.degrees(east_m / (N * math.cos(math.radians(lat0_deg))))
    lon = wrap_deg(lon)
    return lat, lon
