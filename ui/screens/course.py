"""The course-keeping trial screen of the station: forward view with the bearing strip
and a moving sea, gyro-compass repeater, magnified heading-error indicator with its
rate-of-turn trend, rudder indicator, wheel, rate-of-turn indicator on the study's
fixed scale, and the status line; any instrument the trial's ``instruments`` leaves out
is not drawn. A scheduled course change is announced ``course_change_warning_s`` ahead
and when it happens, on screen and (optionally) by a sound, and logged as
``course_change``. It draws the session's view (experiments.kinds.course.session) and
reads the helm (ui.input.helm)."""

from __future__ import annotations

import pygame

from shiphandling.sim.units import DEG

from ..drawing.instruments import (
    COLORS,
    draw_banner,
    draw_compass,
    draw_forward_view,
    draw_heading_error,
    draw_rot_indicator,
    draw_rudder_indicator,
    draw_wheel,
)
from ..input.calibration import Calibration, load_calibration
from ..input.devices import choose_device
from ..input.helm import HumanHelm
from .base import TrialScreen

__all__ = ["CourseKeepingScreen", "layout"]

CHANGED_BANNER_S = 6.0


def layout(size) -> dict[str, pygame.Rect]:
    """Rects of the trial screen for a window of ``size`` (any aspect)."""
    w, h = size
    status_h = max(28, int(h * 0.045))
    view = pygame.Rect(0, 0, w, int(h * 0.38))
    lower = pygame.Rect(0, view.bottom, w, h - view.bottom - status_h)
    col = lower.w // 3
    pad = int(col * 0.04)
    right = pygame.Rect(2 * col + pad, lower.top + pad, col - 2 * pad, lower.h - 2 * pad)
    return {
        "view": view,
        "compass": pygame.Rect(0, lower.top, col, lower.h),
        "rudder": pygame.Rect(col, lower.top + pad, col, int(lower.h * 0.42)),
        "wheel": pygame.Rect(col, lower.top + int(lower.h * 0.45), col, lower.h - int(lower.h * 0.45)),
        "heading_error": pygame.Rect(right.left, right.top, right.w, int(right.h * 0.44)),
        "rot": pygame.Rect(right.left, right.top + int(right.h * 0.52), right.w,
                           int(right.h * 0.44)),
        "status": pygame.Rect(0, h - status_h, w, status_h),
    }


class CourseKeepingScreen(TrialScreen):
    """One course-keeping trial at the station."""

    countdown_hint = "keep the ship on the ordered course"
    score_format = "{:.2f}°"
    feedback_label = "your average heading error: {:.2f}°"
    result_label = "rms heading error {:.2f} deg"
    screenshot_keys = ((pygame.K_RIGHT, 1.2, 8.0), (pygame.K_LEFT, 0.6, 4.0))
    """(key, seconds held, seconds after) the screenshots press before the trial shot."""

    def __init__(self, context, spec):
        super().__init__(context, spec, choose_device(spec.device, context.device_index, 1,
                                                      "the helm", "steering",
                                                      context.open_joystick))
        joy = self.choice.joystick
        cal = load_calibration(joy.get_name(), context.calibration_path) if joy else Calibration()
        self.helm = HumanHelm(spec.dt, self.choice.device, helm_max_deg=spec.ship.rudder_max / DEG,
                              joystick=joy, calibration=cal)
        self.rot_range = context.settings.rot_scale_degpm
        self.warning_s = context.settings.course_change_warning_s
        self._changes = list(spec.course_schedule[1:])
        self._warned: set[float] = set()
        self._changed_at: tuple[float, float] | None = None
        self._last_rudder = 0.0
        self._rudder_rate = 0.0

    def handle_event(self, ev, size) -> None:
        self.helm.handle_event(ev, layout(size)["wheel"])

    def after_step(self, obs) -> list[str]:
        """Announce a scheduled course change ahead (sound) and log it when it comes."""
        tokens = []
        self._rudder_rate = abs(obs.rudder - self._last_rudder) / self.spec.dt
        self._last_rudder = obs.rudder
        for t_change, course in list(self._changes):
            if t_change not in self._warned and obs.t >= t_change - self.warning_s:
                self._warned.add(t_change)
                self.context.sounds.play("course_change")
            if obs.t >= t_change - 1e-9:
                self._changes.remove((t_change, course))
                self._changed_at = (obs.t, course)
                tokens.append("course_change")
                self.context.sounds.play("course_change")
        return tokens

    def hum_level(self) -> float:
        return min(1.0, self._rudder_rate / max(self.spec.ship.rate_max_eff, 1e-9))

    def _cue(self, t: float) -> str | None:
        upcoming = [(tc, c) for tc, c in self._changes if tc - self.warning_s <= t < tc]
        if upcoming:
            tc, c = upcoming[0]
            return f"NEW COURSE {c / DEG % 360:05.1f}° IN {max(0.0, tc - t):.0f} s"
        if self._changed_at and t - self._changed_at[0] < CHANGED_BANNER_S:
            return f"STEER THE NEW COURSE {self._changed_at[1] / DEG % 360:05.1f}°"
        return None

    def draw(self, surface, view, paused: bool, label: str) -> None:
        r = layout(surface.get_size())
        obs = view.observation
        heading, course = obs.heading / DEG, obs.course / DEG
        spec = self.spec
        show = spec.shows
        if show("view"):
            draw_forward_view(surface, r["view"], heading, t=obs.t, course_deg=course,
                              wave_m=spec.sea.wave_height_m, wave_period_s=spec.sea.wave_period_s)
        else:
            pygame.draw.rect(surface, COLORS["panel"], r["view"])
        if show("compass"):
            draw_compass(surface, r["compass"], heading, course)
        if show("rudder"):
            draw_rudder_indicator(surface, r["rudder"], view.rudder_cmd / DEG, obs.rudder / DEG,
                                  spec.ship.rudder_max / DEG)
        if show("wheel"):
            draw_wheel(surface, r["wheel"], self.helm.helm_deg, self.helm.helm_max)
        if show("heading_error"):
            draw_heading_error(surface, r["heading_error"], obs.error / DEG, obs.rate / DEG)
        if show("rot"):
            draw_rot_indicator(surface, r["rot"], obs.rate / DEG * 60.0, self.rot_range)
        cue = self._cue(obs.t)
        if cue:
            draw_banner(surface, r["view"], cue)
        self.draw_status(surface, r["status"], view.time_left_s, paused, label, "steering with")
        self.draw_device_note(surface, r["view"], obs.t)
