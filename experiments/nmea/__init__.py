"""NMEA 0183 output over UDP (IEC 61162-1): sentences, targets, the per-kind feeds, and
attaching a feed to a session or streaming a recorded log. Which feed a trial gets is its
kind's (``kinds.nmea_feed``), chosen by the caller: nothing here imports the kinds."""

from __future__ import annotations

import math
import time

from .feeds import DEFAULT_ORIGIN, NmeaSettings
from .output import parse_target

__all__ = ["NmeaSettings", "settings_from", "attach", "stream_log", "DEFAULT_ORIGIN"]


def settings_from(targets, heading_hz: float = 10.0, position_hz: float = 1.0,
                  origin=DEFAULT_ORIGIN) -> NmeaSettings | None:
    """Settings from target texts (None when there are none: NMEA is off)."""
    if not targets:
        return None
    return NmeaSettings(tuple(parse_target(t) for t in targets), float(heading_hz),
                        float(position_hz), tuple(float(v) for v in origin))


def attach(session, feed):
    """Send ``session``'s rows as NMEA while it runs through ``feed`` (the trial kind's,
    made by the caller: ``kinds.nmea_feed``; None: no NMEA); returns the feed."""
    if feed is not None:
        session.listeners.append(feed)
    return feed


def stream_log(frame, feed, speed: float = 1.0) -> dict:
    """Send a recorded trial's rows (``frame``) through ``feed``, ``speed`` times real
    time (0 = as fast as possible); returns the sender's report."""
    t0 = time.monotonic()
    try:
        for row in frame.itertuples(index=False, name=None):
            if speed > 0:
                wait = feed.value(row, "t_s") / speed - (time.monotonic() - t0)
                if wait > 0:
                    time.sleep(wait)
            feed(row)
    finally:
        feed.close()
    return feed.report()


def pace(k: int, dt: float, speed: float, t0: float) -> None:
    """Sleep until step ``k`` is due at ``speed`` x real time from ``t0`` (monotonic)."""
    if speed > 0 and math.isfinite(speed):
        wait = k * dt / speed - (time.monotonic() - t0)
        if wait > 0:
            time.sleep(wait)
