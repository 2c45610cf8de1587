"""Thruster layouts from tables (the TOML schema of shipdata.dp and a sidecar's
``layout``): the loader that turns ``[[thruster]]`` tables (degrees; None or absent = no
limit) into sim.dp.thrusters.Thruster and ThrusterLayout, with the keys checked. It
lived in sim, which holds physics only (issue 30 item 5)."""

from __future__ import annotations

import math
from dataclasses import replace

from shiphandling.sim.dp.thrusters import LayoutError, Thruster, ThrusterLayout
from shiphandling.sim.units import DEG

from .toml_files import check_keys

__all__ = ["thruster_from_table", "layout_from_dict"]

_KEYS = {"name", "x", "y", "center_deg", "theta_max_deg", "thrust_max", "slew_rate_max_degps",
         "thrust_rate_max"}


def thruster_from_table(t: dict, where: str, i: int) -> Thruster:
    """One ``[[thruster]]`` table (degrees, None or absent = no limit) as a Thruster."""
    check_keys(t, _KEYS, where, LayoutError, required=("x", "y", "center_deg"),
               list_known=False)

    def opt(key, default):
        v = t.get(key)
        return default if v is None else float(v)
    try:
        thr = Thruster(str(t.get("name", f"No. {i}")), float(t["x"]), float(t["y"]),
                       float(t["center_deg"]) * DEG, opt("theta_max_deg", 90.0) * DEG,
                       opt("thrust_max", math.inf), opt("slew_rate_max_degps", math.inf) * DEG,
                       opt("thrust_rate_max", math.inf))
    except (TypeError, ValueError) as exc:
        raise LayoutError(f"{where}: {exc}") from None
    for k in ("thrust_max", "slew_rate_max", "thrust_rate_max"):
        if not getattr(thr, k) > 0:
            raise LayoutError(f"{where}: {k} must be > 0, got {getattr(thr, k)!r}")
    return thr


def layout_from_dict(d: dict) -> ThrusterLayout:
    """Inverse of :meth:`ThrusterLayout.to_dict` (also accepts the TOML tables): a
    sidecar's ``exact_rad`` rebuilds the layout bit for bit."""
    out = []
    for i, t in enumerate(d["thrusters"], start=1):
        t = dict(t)
        exact = t.pop("exact_rad", None)
        thr = thruster_from_table(t, f"layout {d.get('name', '?')!r} thruster[{i}]", i)
        if exact is not None:
            thr = replace(thr, center=float(exact[0]), theta_max=float(exact[1]),
                          slew_rate_max=float(exact[2]))
        out.append(thr)
    return ThrusterLayout(tuple(out), str(d.get("name", "layout")))
