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

from .live import JOYSTICK_MOVE, LiveInput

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


class DPHumanInput(LiveInput):
    """Force command from a person (module docstring; ui.input.live: keys and the
    joystick both live, the last one used wins). ``raw`` holds the three deflections in
    [-1, 1] last sampled (what the log records)."""

    kind = "human"

    def __init__(self, tau_max, dt: float, device: str = "keyboard", joystick=None,
                 axes=AXES, dead_zone: float = 0.05, key_rate: float = 0.5):
        self.tau_max = np.asarray(tau_max, float)
        self.dt = dt
        self.axes, self.dead_zone, self.key_rate = tuple(axes), dead_zone, key_rate
        self.deflection = np.zeros(3)
        self._held = np.zeros(3)
        self._last_stick = None
        self.raw = (math.nan,) * 3
        self._init_live(device, joystick)

    # ------------------------------------------------------------------ events
    def handle_event(self, ev, rect=None) -> None:
        """Update the device state (tokens to log: take_events)."""
        if ev.type in (pygame.KEYDOWN, pygame.KEYUP) and ev.key in _KEYS:
            axis, sign = _KEYS[ev.key]
            if ev.type == pygame.KEYDOWN:
                self._held[axis] = sign
                self._use("keyboard")
            elif self._held[axis] == sign:
                self._held[axis] = 0
        elif ev.type == pygame.KEYDOWN and ev.key == pygame.K_x:
            self._use("keyboard")
            self.deflection[:] = 0.0
        else:
            lost = self.joystick is not None
            self._joystick_event(ev, lambda joy: joy.get_numaxes() >= axes_needed(self.axes))
            if lost and self.joystick is None:
                self.deflection[:] = 0.0

    def release_all(self) -> None:
        """Forget held keys (pause, dialogs, focus loss); the levers stay where they are."""
        self._held[:] = 0

    def hold_pressed(self, pressed) -> None:
        """At a resume: the force keys the keyboard holds now count as held."""
        for k, (axis, sign) in _KEYS.items():
            if pressed[k]:
                self._held[axis] = sign
                self._use("keyboard")

    # ---------------------------------------------------------------- sampling
    def _axis(self, i: int, invert: bool) -> float:
        v = float(self.joystick.get_axis(i))
        v = -v if invert else v
        if abs(v) < self.dead_zone:
            return 0.0
        return max(-1.0, min(1.0, math.copysign((abs(v) - self.dead_zone) / (1 - self.dead_zone), v)))

    def command(self, obs=None) -> np.ndarray:
        """tau (N, N, N m) now; called once per physics step."""
        if self.joystick is not None:
            stick = np.array([self._axis(a, inv) for a, inv in zip(self.axes, INVERT)])
            if self._last_stick is None or np.max(np.abs(stick - self._last_stick)) > 2 * JOYSTICK_MOVE:
                if self._last_stick is not None or self.device == "joystick":
                    self._use("joystick")
                self._last_stick = stick
            if self.device == "joystick":
                self.deflection = stick
                self._last_stick = stick
        if self.device == "keyboard":
            self.deflection = np.clip(self.deflection + self._held * self.key_rate * self.dt,
                                      -1.0, 1.0)
        self.raw = tuple(float(v) for v in self.deflection)
        return self.deflection * self.tau_max

    def params(self) -> dict:
        d = {"kind": "human", "device": self.requested, "tau_max": self.tau_max.tolist(),
             "key_rate_per_s": self.key_rate}
        if self.joystick is not None:
            d.update(joystick=getattr(self.joystick, "get_name", lambda: "?")(),
                     axes=list(self.axes), dead_zone=self.dead_zone)
        return d
