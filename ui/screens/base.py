"""What every trial screen shares: the device choice (ui.input.devices) and how a
fallback is recorded (sidecar ``device_note``, ``keyboard_fallback`` event, banner),
and the status line."""

from __future__ import annotations

from ..drawing.instruments import COLORS, draw_status, text
from ..input.devices import DeviceChoice

__all__ = ["TrialScreen"]


class TrialScreen:
    """Base of the station's trial screens. Subclasses build ``self.helm`` from
    ``self.choice`` and implement ``handle_event`` and ``draw``."""

    interface = "pygame station"
    countdown_hint = ""
    feedback_label = "{:.2f}"
    result_label = "{:.2f}"

    def __init__(self, station, spec, choice: DeviceChoice):
        self.station, self.spec, self.choice = station, spec, choice
        if choice.note:
            station.message = choice.note

    @property
    def device_note(self) -> str | None:
        return self.choice.note

    def helm_info(self) -> dict:
        info = self.helm.params()
        if self.choice.note:
            info.update(requested_device="joystick", device_note=self.choice.note)
        return info

    def on_open(self, session) -> None:
        """The session is open: log a fallback at its start."""
        if self.choice.note:
            session.event("keyboard_fallback")

    def draw_status(self, surface, rect, spec, time_left_s: float, paused: bool,
                    participant: str, label: str) -> None:
        left = f"{spec.trial}{' (practice)' if spec.practice else ''} - {participant}"
        mins, secs = divmod(int(time_left_s), 60)
        right = f"{label}: {self.helm.device}   time left {mins}:{secs:02d}"
        draw_status(surface, rect, left, right, "PAUSED" if paused else "")

    def draw_note(self, surface, rect) -> None:
        """The fallback banner at the top of ``rect``."""
        if self.choice.note:
            text(surface, self.choice.note, (rect.centerx, rect.top + 8),
                 max(12, int(rect.h * 0.026)), COLORS["lubber"], anchor="midtop", bold=True)
