"""The helm station (ui.station.station.Station) and :func:`run_session`, which opens its
window for one participant's session."""

from __future__ import annotations

from pathlib import Path

import pygame

from ..input.devices import open_joystick
from ..screens.course import layout
from ..window import DisplayError, check_display
from .context import StationContext
from .states import INPUT_GUARD_S, State, alert_panel, duration_words
from .station import Station

__all__ = ["Station", "State", "StationContext", "layout", "run_session", "DisplayError",
           "check_display", "INPUT_GUARD_S", "alert_panel", "duration_words"]


def run_session(study, out_dir: Path, participant: str | None = None, size=(1280, 800),
                fullscreen: bool = False, device: int | None = None, calibrate: bool = False,
                dp_axes=None, rerun_changed: bool = False, display: int = 0,
                nmea=None) -> list[dict]:
    """Open the station window, calibrate the joystick first if asked, run one
    participant's session and close the window; returns the per-trial results."""
    from ..input.calibration import calibrate as calibration_screen

    station = Station(study, out_dir, participant=participant, size=size, dp_axes=dp_axes,
                      fullscreen=fullscreen, device=device, rerun_changed=rerun_changed,
                      display=display, nmea=nmea)
    try:
        if calibrate:
            joy = open_joystick(device)
            if joy is None:
                raise ValueError("--calibrate: no joystick connected")
            calibration_screen(joy)
        return station.run()
    finally:
        pygame.quit()
