"""What every trial screen shares: the device choice (ui.input.devices) and how a
fallback is recorded (sidecar ``device_note``, ``keyboard_fallback`` event, banner),
the status line, and the hooks the station calls after every physics step."""

from __future__ import annotations

from ..drawing.instruments import COLORS, draw_status, text
from ..input.devices import DeviceChoice

__all__ = ["TrialScreen"]

DEVICE_NAMES = {"keyboard": "keyboard", "mouse": "mouse", "joystick": "joystick"}


class TrialScreen:
    """Base of the station's trial screens. A screen reads the station's
    ui.station.context.StationContext (devices, settings, sounds); subclasses build
    ``self.helm`` from ``self.choice`` and implement ``handle_event`` and ``draw``."""

    interface = "pygame station"
    countdown_hint = ""
    score_format = "{:.2f}"
    """A score as the volunteer reads it, with its unit."""
    feedback_label = "{:.2f}"
    result_label = "{:.2f}"
    screenshot_keys: tuple = ()
    covers_screen = False
    """True when ``draw`` paints every pixel (the station then skips clearing the frame)."""

    def __init__(self, context, spec, choice: DeviceChoice):
        self.context, self.spec, self.choice = context, spec, choice
        self._shown_device = None
        self._device_banner_until = -1.0

    @property
    def device_note(self) -> str | None:
        return self.choice.note

    def helm_info(self) -> dict:
        info = self.helm.params()
        if self.choice.note:
            info.update(requested_device=self.choice.requested, device_note=self.choice.note)
        return info

    def on_open(self, session) -> None:
        """The session is open: log a fallback at its start."""
        if self.choice.note:
            session.event("keyboard_fallback", wall_s=0.0)

    def after_step(self, obs) -> list[str]:
        """Event tokens to log after a physics step (course changes and the like)."""
        return []

    def hum_level(self) -> float:
        """The steering-gear hum's loudness now, 0..1 (0: none)."""
        return 0.0

    def draw_status(self, surface, rect, time_left_s: float, paused: bool, label: str,
                    device_word: str) -> None:
        mins, secs = divmod(int(time_left_s), 60)
        right = f"{device_word}: {DEVICE_NAMES.get(self.helm.device, self.helm.device)}   " \
                f"time left {mins}:{secs:02d}"
        sounds = self.context.sounds
        if sounds is not None and sounds.no_device:
            label = f"{label}   SOUND OFF: no audio device"
        draw_status(surface, rect, label, right, "PAUSED" if paused else "")

    def draw_device_note(self, surface, rect, t: float, top: bool = False) -> None:
        """The fallback note, or for a few seconds which device now steers (at the
        bottom of ``rect``, or its top)."""
        if self.helm.device != self._shown_device:
            if self._shown_device is not None:
                self._device_banner_until = t + 3.0
            self._shown_device = self.helm.device
        msg = self.choice.note if self.choice.note and self.helm.device == self.choice.device \
            else None
        if t < self._device_banner_until:
            msg = f"now using the {self.helm.device}"
        if msg:
            size = max(14, int(rect.h * (0.03 if top else 0.05)))
            text(surface, msg, (rect.centerx, rect.top + 8) if top else (rect.centerx, rect.bottom - 8),
                 size, COLORS["alert"], anchor="midtop" if top else "midbottom", bold=True)
