"""Opening the input device a trial asks for, in one place for every screen: the
joystick (by index) when it is connected and has the axes the screen needs, else the
keyboard, with a note saying why (shown on screen, kept in the sidecar's
``device_note`` and logged as a ``keyboard_fallback`` event)."""

from __future__ import annotations

from dataclasses import dataclass

import pygame

__all__ = ["DeviceChoice", "choose_device", "open_joystick"]


@dataclass(frozen=True)
class DeviceChoice:
    """The device a trial steers with: ``device`` (keyboard | mouse | joystick), the
    joystick object when it is one, and ``note`` when the request was not met."""

    device: str
    joystick: object | None = None
    note: str | None = None
    requested: str = "keyboard"

    @property
    def fell_back(self) -> bool:
        return self.note is not None


def open_joystick(index: int | None):
    """Joystick ``index`` (default 0), or None when it is not connected."""
    pygame.joystick.init()
    idx = index or 0
    if idx >= pygame.joystick.get_count():
        return None
    return pygame.joystick.Joystick(idx)


def choose_device(requested: str, index: int | None, axes_needed: int, purpose: str,
                  verb: str, opener=None, axes_detail: str = "") -> DeviceChoice:
    """The device for a trial: a joystick when one was asked for (``requested ==
    "joystick"`` or an ``index`` given) and it has ``axes_needed`` axes, else the
    keyboard with a note (``purpose`` names what needs the axes, ``verb`` what the
    person does: "steering", "commanding"). ``opener(index)`` opens the joystick
    (default :func:`open_joystick`; tests hand in fakes)."""
    if index is None and requested != "joystick":
        return DeviceChoice(requested, requested=requested)
    joy = (opener or open_joystick)(index)
    if joy is None:
        return DeviceChoice("keyboard", None,
                            f"no joystick found: {verb} with the keyboard", "joystick")
    n = joy.get_numaxes()
    if n < axes_needed:
        return DeviceChoice("keyboard", None,
                            f"joystick '{joy.get_name()}' has {n} axis(es); {purpose} needs "
                            f"{axes_needed}{axes_detail}: {verb} with the keyboard", "joystick")
    return DeviceChoice("joystick", joy, requested="joystick")
