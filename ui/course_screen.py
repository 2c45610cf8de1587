"""The course-keeping trial screen of the station: forward view, compass, rudder
indicator, wheel, rate-of-turn indicator and status line, and the helm it reads
(ui.helm_input). The station's flow (ui.station) drives it through the same small
interface as the DP screen (ui.dp_screen): ``helm``, ``open_session``,
``handle_event``, ``error_sample``, ``draw``."""

from __future__ import annotations

from pathlib import Path

import pygame

from experiments.runner import TrialSession
from sim.ship import DEG

from .helm_input import Calibration, HumanHelm, load_calibration
from .instruments import (draw_compass, draw_forward_view, draw_rot_indicator,
                          draw_rudder_indicator, draw_status, draw_wheel)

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


class CourseKeepingScreen:
    """One course-keeping trial at the station (``station`` gives the joystick,
    calibration and message line)."""

    countdown_hint = "keep the ship on the ordered course"
    feedback_label = "your rms heading error: {:.2f} deg"
    score_name = "rms_heading_deg"          # what the station's results call the feedback score

    def __init__(self, station, spec):
        self.station, self.spec = station, spec
        self.helm = self._make_helm()
        # rate-of-turn scale: the first round range above a quarter of the ship's steady
        # rate at full rudder in the linear model (fast small ships get a wider scale)
        steady = abs(spec.ship.K) * spec.ship.rudder_max / DEG * 60.0
        self.rot_range = next((r for r in (30.0, 60.0, 90.0, 120.0, 180.0, 300.0)
                               if r >= steady / 4), 300.0)

    def _make_helm(self) -> HumanHelm:
        st, spec = self.station, self.spec
        device = "joystick" if st.device_index is not None else spec.device
        joy = st._open_joystick() if device == "joystick" else None
        if device == "joystick" and joy is None:
            st.message = "no joystick found: steering with the keyboard"
            device = "keyboard"
        elif device == "joystick" and joy.get_numaxes() < 1:
            st.message = "joystick has no axes: steering with the keyboard"
            device, joy = "keyboard", None
        cal = load_calibration(joy.get_name(), st.calibration_path) if joy else Calibration()
        limit = spec.ship.rudder_max / DEG
        return HumanHelm(spec.dt, device, helm_max_deg=limit, joystick=joy, calibration=cal)

    def open_session(self, folder: Path) -> TrialSession:
        return TrialSession(self.spec, folder, self.helm, helm_info=self.helm.params(),
                            extra_meta={"interface": "pygame station"}).open()

    def handle_event(self, ev, size) -> str | None:
        return self.helm.handle_event(ev, layout(size)["wheel"])

    @staticmethod
    def error_sample(obs) -> float:
        """The feedback score's sample: heading error (deg)."""
        return obs.error / DEG

    def draw(self, surface, session, paused: bool, participant: str) -> None:
        r = layout(surface.get_size())
        state = session.sim.state
        obs = session.observation()
        heading = obs.heading / DEG
        spec = session.spec
        draw_forward_view(surface, r["view"], heading)
        draw_compass(surface, r["compass"], heading, obs.course / DEG)
        draw_rudder_indicator(surface, r["rudder"], state.delta_cmd / DEG, state.delta / DEG,
                              spec.ship.rudder_max / DEG)
        draw_wheel(surface, r["wheel"], self.helm.helm_deg, self.helm.helm_max)
        if spec.rot_indicator:
            draw_rot_indicator(surface, r["rot"], obs.rate / DEG * 60.0, self.rot_range)
        left = f"{spec.trial}{' (practice)' if spec.practice else ''} - {participant}"
        mins, secs = divmod(int(session.time_left_s), 60)
        right = f"helm: {self.helm.device}   time left {mins}:{secs:02d}"
        draw_status(surface, r["status"], left, right, "PAUSED" if paused else "")
