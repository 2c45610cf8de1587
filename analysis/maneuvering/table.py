"""Every standard maneuver on a list of ships, one row each: the figures of sim.maneuvers,
the analytic spiral loop width (AII.1) beside the simulated reverse spiral's, and the
IMO criteria (analysis.maneuvering.imo) with their scope."""

from __future__ import annotations

import math

from shiphandling.sim import maneuvers
from shiphandling.sim.ship import loop_width

from ..report.jsonsafe import json_safe
from .imo import applies_to, imo_criteria, scope_note, verdict

__all__ = ["maneuver_rows", "run_all", "MANEUVERS"]

MANEUVERS = ("zigzag_10", "zigzag_20", "turning", "reverse_spiral", "pull_out")
"""The maneuvers of ``maneuver all``, in the order they are run and reported."""


def run_all(ships, advance=None) -> list[dict]:
    """Per ship, its results of :data:`MANEUVERS` (sim.maneuvers objects): zig-zags 10/10
    and 20/20, turning at 35 deg (or the rudder limit), reverse spiral, pull-out from 20
    deg. ``advance(n)`` is called as work finishes (n ship-maneuvers at a time)."""
    ships = list(ships)
    tick = advance or (lambda n: None)
    zz10 = maneuvers.zigzag(ships, 10.0)
    tick(len(ships))
    zz20 = maneuvers.zigzag(ships, 20.0)
    tick(len(ships))
    hard = min(35.0, min(math.degrees(s.rudder_max) for s in ships))
    turn = maneuvers.turning_circle(ships, hard)
    tick(len(ships))
    pull = maneuvers.pull_out(ships, 20.0)
    tick(len(ships))
    out = []
    for i, s in enumerate(ships):
        spiral = maneuvers.reverse_spiral(s)
        tick(1)
        out.append({"zigzag_10": zz10[i], "zigzag_20": zz20[i], "turning": turn[i],
                    "reverse_spiral": spiral, "pull_out": pull[i]})
    return out


def maneuver_rows(ships, results: list[dict] | None = None) -> list[dict]:
    """One JSON-safe row per ship (of :func:`run_all`'s ``results``, run here when not
    given): the summaries, the IMO rows, ``imo_applies`` and ``imo_passed`` (None where
    the standard does not apply: under 100 m) and the one-line ``imo_verdict``."""
    ships = list(ships)
    results = run_all(ships) if results is None else results
    rows = []
    for s, res in zip(ships, results):
        imo = imo_criteria(s, res["zigzag_10"], res["zigzag_20"], res["turning"])
        judged = [r["passed"] for r in imo if r["passed"] is not None]
        rows.append(json_safe({
            "ship": s.name, "L_m": s.L, "L_over_V": s.L_over_V,
            "course_unstable": s.course_unstable,
            "loop_width_analytic_deg": math.degrees(loop_width(s.K, s.alpha)),
            "loop_width_reverse_spiral_deg": res["reverse_spiral"].loop_width_deg,
            "zigzag_10": res["zigzag_10"].summary(), "zigzag_20": res["zigzag_20"].summary(),
            "turning": res["turning"].summary(), "pull_out": res["pull_out"].summary(),
            "imo": imo, "imo_applies": applies_to(s),
            "imo_passed": all(judged) if applies_to(s) else None,
            "imo_verdict": verdict(s, imo), "imo_note": scope_note(s),
        }))
    return rows
