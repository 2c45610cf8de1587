"""The course-keeping trial screen of the station: forward view, compass, rudder
indicator, wheel, rate-of-turn indicator and status line, and the helm it reads
(ui.input.helm). It draws the session's view (experiments.kinds.course.session)."""

from __future__ import annotations

import pygame

from sim.units import DEG

from ..drawing.instruments import (
    draw_compass,
    draw_forward_view,
    draw_rot_indicator,
    draw_rudder_indicator,
    draw_wheel,
)
from ..input.calibration import Calibration, load_calibration
from ..input.devices import choose_device
from ..input.helm import HumanHelm
from .base import TrialScreen

__all__ = ["CourseKeepingScreen", "layout"]


def layout(size) -> dict[str, pygame.Rect]:
    """Rects of the trial screen for a window of ``size`` (any aspect)."""
    w, h = size
    status_h = max(24, int(h * 0.045))
    view = pygame.Rect(0, 0, w, int(h * 0.42))
    lower = pygame.Rect(0, view.bottom, w, h - view.bottom - status_h)
    col = lower.w // 3
    return {
        "view": view,
        "compass": pygame.Rect(0, lower.top, col, lower.h),
        "rudder": pygame.Rect(col, lower.top, col, int(lower.h * 0.38)),
        "wheel": pygame.Rect(col, lower.top + int(lower.h * 0.38), col, lower.h - int(lower.h * 0.38)),
        "rot": pygame.Rect(2 * col + col * 0.08, lower.top + lower.h * 0.3, col * 0.84, lower.h * 0.36),
        "status": pygame.Rect(0, h - status_h, w, status_h),
    }


class CourseKeepingScreen(TrialScreen):
    """One course-keeping trial at the station."""

    countdown_hint = "keep the ship on the ordered course"
    feedback_label = "your rms heading error: {:.2f} deg"
    result_label = "rms heading {:.2f} deg"
    screenshot_keys = ((pygame.K_RIGHT, 1.2, 8.0), (pygame.K_LEFT, 0.6, 4.0))
    """(key, seconds held, seconds after) the screenshots press before the trial shot."""

    def __init__(self, station, spec):
        super().__init__(station, spec, choose_device(spec.device, station.device_index, 1,
                                                      "the helm", "steering",
                                                      station.open_joystick))
        joy = self.choice.joystick
        cal = load_calibration(joy.get_name(), station.calibration_path) if joy else Calibration()
        self.helm = HumanHelm(spec.dt, self.choice.device, helm_max_deg=spec.ship.rudder_max / DEG,
                              joystick=joy, calibration=cal)
        # rate-of-turn scale: the first round range above a quarter of the ship's steady
        # rate at full rudder in the linear model (fast small ships get a wider scale)
        steady = abs(spec.ship.K) * spec.ship.rudder_max / DEG * 60.0
        self.rot_range = next((r for r in (30.0, 60.0, 90.0, 120.0, 180.0, 300.0)
                               if r >= steady / 4), 300.0)

    def handle_event(self, ev, size) -> str | None:
        return self.helm.handle_event(ev, layout(size)["wheel"])

    def draw(self, surface, view, paused: bool, participant: str) -> None:
        r = layout(surface.get_size())
        obs = view.observation
        heading = obs.heading / DEG
        spec = self.spec
        draw_forward_view(surface, r["view"], heading)
        draw_compass(surface, r["compass"], heading, obs.course / DEG)
        draw_rudder_indicator(surface, r["rudder"], view.rudder_cmd / DEG, obs.rudder / DEG,
                              spec.ship.rudder_max / DEG)
        draw_wheel(surface, r["wheel"], self.helm.helm_deg, self.helm.helm_max)
        if spec.rot_indicator:
            draw_rot_indicator(surface, r["rot"], obs.rate / DEG * 60.0, self.rot_range)
        self.draw_status(surface, r["status"], spec, view.time_left_s, paused, participant, "helm")
        self.draw_note(surface, r["view"])
