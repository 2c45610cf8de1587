"""Every standard maneuver on a list of ships, one row each: the figures of sim.maneuvers,
the analytic spiral loop width (AII.1) beside the simulated reverse spiral's, and the
IMO criteria (analysis.maneuvering.imo)."""

from __future__ import annotations

import math

from shiphandling.sim import maneuvers
from shiphandling.sim.ship import loop_width

from ..report.jsonsafe import json_safe
from .imo import imo_criteria

__all__ = ["maneuver_rows"]


def maneuver_rows(ships) -> list[dict]:
    """One JSON-safe row per ship (zig-zags 10/10 and 20/20, turning at 35 deg or the
    rudder limit, reverse spiral, pull-out from 20 deg, IMO rows)."""
    ships = list(ships)
    zz10 = maneuvers.zigzag(ships, 10.0)
    zz20 = maneuvers.zigzag(ships, 20.0)
    hard = min(35.0, min(math.degrees(s.rudder_max) for s in ships))
    turn = maneuvers.turning_circle(ships, hard)
    pull = maneuvers.pull_out(ships, 20.0)
    rows = []
    for i, s in enumerate(ships):
        spiral = maneuvers.reverse_spiral(s)
        imo = imo_criteria(s, zz10[i], zz20[i], turn[i])
        rows.append(json_safe({
            "ship": s.name, "L_over_V": s.L_over_V, "course_unstable": s.course_unstable,
            "loop_width_analytic_deg": math.degrees(loop_width(s.K, s.alpha)),
            "loop_width_reverse_spiral_deg": spiral.loop_width_deg,
            "zigzag_10": zz10[i].summary(), "zigzag_20": zz20[i].summary(),
            "turning": turn[i].summary(), "pull_out": pull[i].summary(), "imo": imo,
            "imo_passed": all(r["passed"] for r in imo if r["passed"] is not None),
        }))
    return rows
