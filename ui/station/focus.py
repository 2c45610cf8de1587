"""Whether the station's window has the keyboard: the last focus event and, every frame,
the window system's own answer (a focus lost while no event reached the station counts,
so a running trial pauses however the focus went)."""

from __future__ import annotations

import os

import pygame

__all__ = ["FocusWatch", "keyboard_focus"]


def keyboard_focus() -> bool:
    """The window system's answer, where there is one (a dummy or offscreen driver has
    no window to focus: there, only focus events count)."""
    if os.environ.get("SDL_VIDEODRIVER", "") in ("dummy", "offscreen"):
        return True
    return bool(pygame.key.get_focused())


class FocusWatch:
    """``note`` every event; ``focused`` asks the events and ``probe`` (injectable)."""

    def __init__(self, probe=None):
        self.probe = probe or keyboard_focus
        self.by_events = True

    def note(self, ev) -> None:
        if ev.type in (pygame.WINDOWFOCUSLOST, pygame.WINDOWFOCUSGAINED):
            self.by_events = ev.type == pygame.WINDOWFOCUSGAINED
        elif ev.type == pygame.KEYDOWN:          # a key that reached us: we have the focus
            self.by_events = True

    @property
    def focused(self) -> bool:
        return self.by_events and self.probe()
