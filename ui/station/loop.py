"""The station's frame loop (ui.station.station.Station.run)."""

from __future__ import annotations

import time

import pygame

__all__ = ["run_frames"]


def run_frames(station, max_frames: int | None = None) -> list[dict]:
    """Run ``station``'s session until its end screen is closed (or ``max_frames``):
    every frame reads the clock once, runs the script, handles the events, advances the
    trial by the wall time elapsed and draws; a trial still open at the end is aborted
    (``session_closed``) and the I/O thread drained."""
    last = station.tick()
    try:
        while station.running and (max_frames is None or station.frame < max_frames):
            now = station.tick()
            elapsed, last = now - last, now
            if station.script is not None:
                station.script(station.frame, station)
            for ev in pygame.event.get():
                station.handle(ev)
            station.update(elapsed)
            t0 = time.perf_counter()
            station.draw()
            pygame.display.flip()
            station.frame_times.append(time.perf_counter() - t0)
            station.frame += 1
            if station.fps:
                station.pacer.tick(station.fps)
        if station.session is not None:
            station.log_event("session_closed")
            station.finish_trial("aborted")
    finally:
        station.close()
    return station.results
