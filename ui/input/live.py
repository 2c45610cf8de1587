"""What every person's input device shares at the station: all devices stay live and
the most recent input wins, every switch is an event, held keys are cleared on pause,
dialogs and focus loss, and a lost joystick is reported.

An input (ui.input.helm.HumanHelm, ui.input.dp.DPHumanInput) keeps ``device`` (the
device whose value is applied now; what ``raw`` means) and ``requested`` (what the
trial asked for: a lost joystick makes the input ``connected`` False until it is back
or the person chooses the keyboard). Event tokens it wants logged (``input_keyboard``,
``input_mouse``, ``input_joystick``, ``device_lost``, ``device_restored``) are collected
in :meth:`take_events`; the station logs them with their simulated and wall time.
"""

from __future__ import annotations

import pygame

__all__ = ["LiveInput", "JOYSTICK_MOVE"]

JOYSTICK_MOVE = 0.04
"""A joystick axis that moves more than this (fraction of full travel) since the last
sample takes over from the keyboard or mouse."""


class LiveInput:
    """Mixin: device switching, event tokens, joystick loss and return."""

    def _init_live(self, device: str, joystick) -> None:
        self.requested = device
        self.device = "joystick" if device == "joystick" and joystick is not None else (
            "keyboard" if device == "joystick" else device)
        self.joystick = joystick
        self._tokens: list[str] = []

    def _use(self, device: str) -> None:
        """Make ``device`` the active one (logged as ``input_<device>`` on a change)."""
        if device != self.device:
            self.device = device
            self._tokens.append(f"input_{device}")

    def take_events(self) -> list[str]:
        """The tokens gathered since the last call (to be logged)."""
        out, self._tokens = self._tokens, []
        return out

    def use_keyboard(self) -> None:
        """The person chose the keyboard (a lost joystick is no longer waited for)."""
        self.requested = "keyboard"
        self.joystick = None
        self._use("keyboard")

    @property
    def connected(self) -> bool:
        """False while the trial asks for a joystick that is not there."""
        return self.requested != "joystick" or self.joystick is not None

    def _joystick_event(self, ev, usable) -> None:
        """JOYDEVICEREMOVED / JOYDEVICEADDED; ``usable(joy)`` tells whether an added
        joystick can serve (enough axes)."""
        if ev.type == pygame.JOYDEVICEREMOVED and self.joystick is not None:
            mine = getattr(self.joystick, "get_instance_id", lambda: None)()
            if getattr(ev, "instance_id", None) in (None, mine):
                self.joystick = None
                self._tokens.append("device_lost")
                if self.device == "joystick":
                    self._use("keyboard")
                    self._tokens.pop()          # the loss says it; no separate switch
                    self.device = "keyboard"
        elif ev.type == pygame.JOYDEVICEADDED and self.requested == "joystick" \
                and self.joystick is None:
            try:
                joy = pygame.joystick.Joystick(ev.device_index)
            except (pygame.error, AttributeError):
                return
            if usable(joy):
                self.joystick = joy
                self._tokens.append("device_restored")
