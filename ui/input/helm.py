"""The human helm: keyboard, mouse drag on the wheel, or a joystick / steering-wheel axis.

:class:`HumanHelm` has the same ``command(obs) -> delta*`` method as the virtual
helmsmen (sim.controllers), called once per physics step, so the trial code does
not know who steers. Events update the device state each frame; ``command`` samples
it every step (the keyboard's helm rate is integrated per step). A joystick axis goes
through its calibration (ui.input.calibration).
"""

from __future__ import annotations

import math
from dataclasses import asdict

import pygame

from shiphandling.sim.units import DEG, wrap_deg

from .calibration import Calibration
from .live import JOYSTICK_MOVE, LiveInput

__all__ = ["HumanHelm"]


class HumanHelm(LiveInput):
    """Helm command from a person (ui.input.live: every device live, the last one used
    wins).

    Keyboard: LEFT/RIGHT move the helm at ``key_rate_degps`` while held, C centres.
    Mouse: drag the wheel; the angle swept around the wheel centre turns the helm
    (full helm = 270 deg of wheel). Joystick: an axis through its calibration; it takes
    over when it moves. ``raw`` is the active device's raw value (key direction -1/0/1,
    wheel angle in deg, joystick axis), and every switch is logged.
    """

    kind = "human"

    def __init__(self, dt: float, device: str = "keyboard", helm_max_deg: float = 35.0,
                 key_rate_degps: float = 10.0, joystick=None, axis: int = 0,
                 calibration: Calibration | None = None):
        self.dt = dt
        self.helm_max = helm_max_deg
        self.key_rate = key_rate_degps
        self.axis = axis
        self.calibration = calibration or Calibration()
        self.helm_deg = 0.0
        self.raw = math.nan
        self._keys = {"left": False, "right": False}
        self._drag_angle = None
        self._last_axis = None
        self._init_live(device, joystick)

    # ------------------------------------------------------------------ events
    def handle_event(self, ev, wheel_rect: pygame.Rect | None = None) -> None:
        """Update device state from a pygame event (tokens to log: take_events)."""
        if ev.type in (pygame.KEYDOWN, pygame.KEYUP):
            down = ev.type == pygame.KEYDOWN
            if ev.key in (pygame.K_LEFT, pygame.K_RIGHT):
                self._keys["left" if ev.key == pygame.K_LEFT else "right"] = down
                if down:
                    self._use("keyboard")
            elif ev.key == pygame.K_c and down:
                self._use("keyboard")
                self.helm_deg = 0.0
        elif ev.type == pygame.MOUSEBUTTONDOWN and ev.button == 1 and wheel_rect is not None \
                and wheel_rect.collidepoint(ev.pos):
            self._drag_angle = self._angle(ev.pos, wheel_rect)
            self._use("mouse")
        elif ev.type == pygame.MOUSEBUTTONUP and ev.button == 1:
            self._drag_angle = None
        elif ev.type == pygame.MOUSEMOTION and self._drag_angle is not None and wheel_rect is not None:
            a = self._angle(ev.pos, wheel_rect)
            delta = wrap_deg(a - self._drag_angle)
            self._drag_angle = a
            self._use("mouse")
            self._set(self.helm_deg + delta * self.helm_max / 270.0)
            self.raw = self.helm_deg * 270.0 / self.helm_max
        else:
            self._joystick_event(ev, lambda joy: joy.get_numaxes() > self.axis)

    def release_all(self) -> None:
        """Forget held keys and a drag (pause, dialogs, focus loss)."""
        self._keys = {"left": False, "right": False}
        self._drag_angle = None

    def hold_pressed(self, pressed) -> None:
        """At a resume: the helm keys the keyboard holds now (``pygame.key.get_pressed()``)
        steer again without being pressed anew."""
        for name, k in (("left", pygame.K_LEFT), ("right", pygame.K_RIGHT)):
            if pressed[k]:
                self._keys[name] = True
                self._use("keyboard")

    @staticmethod
    def _angle(pos, rect) -> float:
        dx, dy = pos[0] - rect.centerx, pos[1] - rect.centery
        return math.degrees(math.atan2(dx, -dy))

    def _set(self, deg: float) -> None:
        self.helm_deg = max(-self.helm_max, min(self.helm_max, deg))

    # ---------------------------------------------------------------- sampling
    def command(self, obs=None) -> float:
        """The helm command now (rad); called once per physics step."""
        if self.joystick is not None:
            raw = float(self.joystick.get_axis(self.axis))
            travel = abs(self.calibration.right - self.calibration.left)
            moved = self._last_axis is not None and abs(raw - self._last_axis) > JOYSTICK_MOVE * travel
            if self._last_axis is None and self.device == "joystick":
                moved = True
            if moved:
                self._use("joystick")
            if self.device == "joystick":
                self._last_axis = raw
                self.raw = raw
                self._set(self.calibration.normalise(raw) * self.helm_max)
            elif self._last_axis is None:
                self._last_axis = raw
        if self.device == "keyboard":
            direction = int(self._keys["right"]) - int(self._keys["left"])
            self._set(self.helm_deg + direction * self.key_rate * self.dt)
            self.raw = float(direction)
        return self.helm_deg * DEG

    def params(self) -> dict:
        d = {"kind": "human", "device": self.requested, "helm_max_deg": self.helm_max,
             "key_rate_degps": self.key_rate, "inputs": "keyboard, mouse and joystick live; "
             "the last used wins (input_* events)"}
        if self.joystick is not None:
            d.update(joystick=getattr(self.joystick, "get_name", lambda: "?")(), axis=self.axis,
                     calibration=asdict(self.calibration))
        return d
