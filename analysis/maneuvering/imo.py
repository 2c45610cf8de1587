"""The IMO Standards for Ship Manoeuvrability (resolution MSC.137(76), 2002) applied to
simulated maneuvers (sim.maneuvers), with L/V from the ship data.

- Turning ability (35 deg rudder): advance <= 4.5 L, tactical diameter <= 5 L.
- Initial turning ability (10 deg rudder): no more than 2.5 L travelled before the
  heading has changed 10 deg (the 10/10 zig-zag's first execute).
- Yaw-checking (10/10 zig-zag): first overshoot <= 10 deg if L/V < 10 s, <= 20 deg if
  L/V >= 30 s, else <= 5 + 0.5 L/V deg; second overshoot <= 25, 40, or
  17.5 + 0.75 L/V deg on the same bands; (20/20 zig-zag) first overshoot <= 25 deg.
- Stopping ability (track reach <= 15 L) needs surge dynamics a Nomoto model does not
  have: reported as not applicable.
"""

from __future__ import annotations

__all__ = ["imo_criteria", "first_overshoot_limit", "second_overshoot_limit"]


def first_overshoot_limit(L_over_V: float) -> float:
    """10/10 zig-zag first overshoot limit (deg)."""
    if L_over_V < 10:
        return 10.0
    return 20.0 if L_over_V >= 30 else 5.0 + 0.5 * L_over_V


def second_overshoot_limit(L_over_V: float) -> float:
    """10/10 zig-zag second overshoot limit (deg)."""
    if L_over_V < 10:
        return 25.0
    return 40.0 if L_over_V >= 30 else 17.5 + 0.75 * L_over_V


def _row(name, value, limit, unit, rule, reached: bool = True):
    """A criterion's row; a maneuver that never reached the point measured (a swing
    the rudder never checked) fails it."""
    if not reached or value != value:
        return {"criterion": name, "value": None, "limit": limit, "unit": unit,
                "rule": rule + " (not reached: the rudder never checked the swing)",
                "passed": False}
    return {"criterion": name, "value": value, "limit": limit, "unit": unit, "rule": rule,
            "passed": bool(value <= limit)}


def imo_criteria(ship, zz10, zz20, turning) -> list[dict]:
    """Rows (criterion, value, limit, unit, rule, passed: True/False; None for a
    criterion that does not apply) for one ship; ``zz10``, ``zz20`` are
    sim.maneuvers.ZigZag results, ``turning`` a 35-deg TurningCircle."""
    lv = ship.L_over_V
    reach = ship.V * zz10.initial_turning_time_s / ship.L
    rows = [
        _row("advance", turning.advance_m / ship.L, 4.5, "L", "<= 4.5 L at 35 deg rudder"),
        _row("tactical diameter", turning.tactical_diameter_m / ship.L, 5.0, "L",
             "<= 5 L at 35 deg rudder"),
        _row("initial turning", reach, 2.5, "L", "<= 2.5 L run before 10 deg of heading "
             "change at 10 deg rudder"),
        _row("10/10 first overshoot", zz10.first_overshoot_deg, first_overshoot_limit(lv),
             "deg", "10 / 20 / 5 + 0.5 L/V deg by L/V"),
        _row("10/10 second overshoot", zz10.second_overshoot_deg, second_overshoot_limit(lv),
             "deg", "25 / 40 / 17.5 + 0.75 L/V deg by L/V"),
        _row("20/20 first overshoot", zz20.first_overshoot_deg, 25.0, "deg", "<= 25 deg"),
    ]
    rows.append({"criterion": "stopping (track reach)", "value": None, "limit": 15.0,
                 "unit": "L", "rule": "<= 15 L; not applicable: a Nomoto model has no surge",
                 "passed": None})
    return rows
