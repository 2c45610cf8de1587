"""The IMO Standards for Ship Manoeuvrability (resolution MSC.137(76), 2002) applied to
simulated maneuvers (sim.maneuvers), with the ship's one L/V (sim.ship.ShipParams).

- Scope: ships of 100 m in length and over (and chemical and gas tankers of any
  length, which a Nomoto preset does not say it is). For a shorter ship every row is
  still measured against its limit, but ``passed`` is None and the rule says the
  standard does not apply.
- Turning ability (35 deg rudder): advance <= 4.5 L, tactical diameter <= 5 L.
- Initial turning ability (10 deg rudder): no more than 2.5 L travelled before the
  heading has changed 10 deg (the 10/10 zig-zag's first execute).
- Yaw-checking (10/10 zig-zag): first overshoot <= 10 deg if L/V < 10 s, <= 20 deg if
  L/V >= 30 s, else <= 5 + 0.5 L/V deg; second overshoot <= 25, 40, or
  17.5 + 0.75 L/V deg on the same bands; (20/20 zig-zag) first overshoot <= 25 deg.
- Stopping ability (track reach <= 15 L) needs surge dynamics a Nomoto model does not
  have: reported as not applicable.

Each maneuver has its own rows (:func:`zigzag_criteria`, :func:`turning_criteria`), so
a single ``maneuver zigzag`` gives its verdict; :func:`imo_criteria` is all of them.
"""

from __future__ import annotations

__all__ = ["imo_criteria", "zigzag_criteria", "turning_criteria", "first_overshoot_limit",
           "second_overshoot_limit", "MIN_LENGTH_M", "applies_to", "scope_note", "verdict"]

MIN_LENGTH_M = 100.0
"""MSC.137(76), 1.2: the standards apply to ships of 100 m in length and over."""

_TURNING_RUDDER_DEG = 35.0
_NOT_REACHED = " (not reached: the rudder never checked the swing)"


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


def applies_to(ship) -> bool:
    """Whether MSC.137(76) applies to ``ship`` by its length."""
    return ship.L >= MIN_LENGTH_M


def scope_note(ship) -> str | None:
    """Why the standard does not apply to ``ship`` (None when it does)."""
    if applies_to(ship):
        return None
    return (f"MSC.137(76) applies to ships of {MIN_LENGTH_M:g} m and over; {ship.name} is "
            f"{ship.L:g} m, so its rows are measured against the limits but not judged")


def _row(ship, name, value, limit, unit, rule, reached: bool = True):
    """A criterion's row; a maneuver that never reached the point measured (a swing
    the rudder never checked) fails it; outside the scope nothing is judged."""
    judged = applies_to(ship)
    if not judged:
        rule += f" (not applicable: L {ship.L:g} m < {MIN_LENGTH_M:g} m)"
    if not reached or value != value:
        return {"criterion": name, "value": None, "limit": limit, "unit": unit,
                "rule": rule + _NOT_REACHED, "passed": False if judged else None,
                "would_pass": False}
    ok = bool(value <= limit)
    return {"criterion": name, "value": value, "limit": limit, "unit": unit, "rule": rule,
            "passed": ok if judged else None, "would_pass": ok}


def zigzag_criteria(ship, zz) -> list[dict]:
    """The rows a zig-zag ``zz`` (sim.maneuvers.ZigZag) is judged by: a 10/10 gives
    initial turning and both overshoots, a 20/20 its first overshoot; other zig-zags
    none (the standard sets no limit for them)."""
    lv = ship.L_over_V
    rudder, execute = round(zz.rudder_deg, 9), round(zz.execute_deg, 9)
    if (rudder, execute) == (10.0, 10.0):
        reach = ship.V * zz.initial_turning_time_s / ship.L
        return [
            _row(ship, "initial turning", reach, 2.5, "L", "<= 2.5 L run before 10 deg of "
                 "heading change at 10 deg rudder"),
            _row(ship, "10/10 first overshoot", zz.first_overshoot_deg,
                 first_overshoot_limit(lv), "deg", "10 / 20 / 5 + 0.5 L/V deg by L/V"),
            _row(ship, "10/10 second overshoot", zz.second_overshoot_deg,
                 second_overshoot_limit(lv), "deg", "25 / 40 / 17.5 + 0.75 L/V deg by L/V"),
        ]
    if (rudder, execute) == (20.0, 20.0):
        return [_row(ship, "20/20 first overshoot", zz.first_overshoot_deg, 25.0, "deg",
                     "<= 25 deg")]
    return []


def turning_criteria(ship, turning) -> list[dict]:
    """Advance and tactical diameter of a turning circle at 35 deg rudder (none at
    another angle)."""
    if round(turning.rudder_deg, 9) != _TURNING_RUDDER_DEG:
        return []
    return [
        _row(ship, "advance", turning.advance_m / ship.L, 4.5, "L", "<= 4.5 L at 35 deg rudder"),
        _row(ship, "tactical diameter", turning.tactical_diameter_m / ship.L, 5.0, "L",
             "<= 5 L at 35 deg rudder"),
    ]


def imo_criteria(ship, zz10, zz20, turning) -> list[dict]:
    """Rows (criterion, value, limit, unit, rule, passed: True/False, None where the
    standard does not apply or the criterion cannot be simulated; would_pass: the
    comparison with the limit) for one ship; ``zz10``, ``zz20`` are
    sim.maneuvers.ZigZag results, ``turning`` a 35-deg TurningCircle."""
    rows = turning_criteria(ship, turning) + zigzag_criteria(ship, zz10) \
        + zigzag_criteria(ship, zz20)
    rows.append({"criterion": "stopping (track reach)", "value": None, "limit": 15.0,
                 "unit": "L", "rule": "<= 15 L; not applicable: a Nomoto model has no surge",
                 "passed": None, "would_pass": None})
    return rows


def verdict(ship, rows: list[dict]) -> str:
    """One line: ``pass``, ``fail: ...`` or, outside the scope, ``not applicable (...)``
    with what the limits would say."""
    if not rows:
        return "no IMO criterion for this maneuver"
    if not applies_to(ship):
        would = [r["criterion"] for r in rows if r.get("would_pass") is False]
        return (f"not applicable (L {ship.L:g} m < {MIN_LENGTH_M:g} m)"
                + ("; beyond the limits: " + ", ".join(would) if would else
                   "; within the limits"))
    failed = [r["criterion"] for r in rows if r["passed"] is False]
    return "pass" if not failed else "fail: " + ", ".join(failed)
