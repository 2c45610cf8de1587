"""The person's force command at the DP station: a joystick or the keyboard.

:class:`DPHumanInput` has the ``command(obs) -> tau`` method of the automatic DP
controller (sim.dp), called once per physics step: tau = deflection x the vessel's
``tau_max`` in surge X, sway Y and yaw N (body axes, N and N m).

Joystick: stick forward = ahead (+X), stick right = to starboard (+Y), twist
clockwise = turn to starboard (+N). Default axes: X from axis 1 (inverted: SDL
reports forward as negative), Y from axis 0, N from axis 2 (the twist of a
flight stick, or the right stick of a gamepad); a dead zone of ``dead_zone`` is
removed. A joystick with fewer than three axes cannot command N: the station falls
back to the keyboard and says so (ui.input.devices).

Keyboard (lever-like, the command holds when the key is released): W/S or UP/DOWN
surge, A/D or LEFT/RIGHT sway, Q/E turn, each at ``key_rate`` of full command per
second while held; X zeroes all three.
"""

from __future__ import annotations

import math

import numpy as np
import pygame

__all__ = ["DPHumanInput", "AXES", "axes_needed"]

AXES = (1, 0, 2)
"""Joystick axes for (X surge, Y sway, N yaw)."""
INVERT = (True, False, False)


def axes_needed(axes=AXES) -> int:
    """How many axes a joystick needs for the axis indices ``axes``."""
    return max(axes) + 1

_KEYS = {pygame.K_w: (0, 1), pygame.K_UP: (0, 1), pygame.K_s: (0, -1), pygame.K_DOWN: (0, -1),
         pygame.K_d: (1, 1), pygame.K_RIGHT: (1, 1), pygame.K_a: (1, -1), pygame.K_LEFT: (1, -1),
         pygame.K_e: (2, 1), pygame.K_q: (2, -1)}


class DPHumanInput:
    """Force command from a person (module docstring). ``raw`` holds the three
    deflections in [-1, 1] last sampled (what the log records)."""

    kind = "human"

    def __init__(self, tau_max, dt: float, device: str = "keyboard", joystick=None,
                 axes=AXES, dead_zone: float = 0.05, key_rate: float = 0.5):
        self.tau_max = np.asarray(tau_max, float)
        self.dt, self.device, self.joystick = dt, device, joystick
        self.axes, self.dead_zone, self.key_rate = tuple(axes), dead_zone, key_rate
        self.deflection = np.zeros(3)
        self._held = np.zeros(3)
        self.raw = (math.nan,) * 3

    # ------------------------------------------------------------------ events
    def handle_event(self, ev, rect=None) -> str | None:
        """Update the device state; returns 'device_lost' / 'device_restored' or None."""
        if ev.type in (pygame.KEYDOWN, pygame.KEYUP) and ev.key in _KEYS:
            axis, sign = _KEYS[ev.key]
            if ev.type == pygame.KEYDOWN:
                self._held[axis] = sign
            elif self._held[axis] == sign:
                self._held[axis] = 0
        elif ev.type == pygame.KEYDOWN and ev.key == pygame.K_x:
            self.deflection[:] = 0.0
        elif ev.type == pygame.JOYDEVICEREMOVED and self.device == "joystick":
            if self.joystick is None or getattr(ev, "instance_id", None) in (
                    None, getattr(self.joystick, "get_instance_id", lambda: None)()):
                self.joystick = None
                self.deflection[:] = 0.0
                return "device_lost"
        elif ev.type == pygame.JOYDEVICEADDED and self.device == "joystick" and self.joystick is None:
            try:
                joy = pygame.joystick.Joystick(ev.device_index)
            except (pygame.error, AttributeError):
                return None
            if joy.get_numaxes() >= axes_needed(self.axes):
                self.joystick = joy
                return "device_restored"
        return None

    def use_keyboard(self) -> None:
        self.device, self.joystick = "keyboard", None

    @property
    def connected(self) -> bool:
        return self.device != "joystick" or self.joystick is not None

    # ---------------------------------------------------------------- sampling
    def _axis(self, i: int, invert: bool) -> float:
        v = float(self.joystick.get_axis(i))
        v = -v if invert else v
        if abs(v) < self.dead_zone:
            return 0.0
        return max(-1.0, min(1.0, math.copysign((abs(v) - self.dead_zone) / (1 - self.dead_zone), v)))

    def command(self, obs=None) -> np.ndarray:
        """tau (N, N, N m) now; called once per physics step."""
        if self.device == "joystick" and self.joystick is not None:
            self.deflection = np.array([self._axis(a, inv) for a, inv in zip(self.axes, INVERT)])
        elif self.device == "keyboard":
            self.deflection = np.clip(self.deflection + self._held * self.key_rate * self.dt,
                                      -1.0, 1.0)
        self.raw = tuple(float(v) for v in self.deflection)
        return self.deflection * self.tau_max

    def params(self) -> dict:
        d = {"kind": "human", "device": self.device, "tau_max": self.tau_max.tolist(),
             "key_rate_per_s": self.key_rate}
        if self.joystick is not None:
            d.update(joystick=getattr(self.joystick, "get_name", lambda: "?")(),
                     axes=list(self.axes), dead_zone=self.dead_zone)
        return d
