"""Opening the station's and the monitor's window: the display checks, and a window that
fits the screen's usable work area with its title bar and frame.

Under a window manager a 1280x800 window on a 1280x800 screen loses its bottom rows to
the decorations (about 40 px with a title bar: the status line went off-screen). SDL knows
the usable bounds (the screen less panels, ``_NET_WORKAREA`` on X11) and, once the window
exists, its border sizes; pygame exposes neither, so they are read from the SDL library
pygame itself loaded (``ctypes``). When the window and its decorations do not fit, the
window is made smaller to fit and placed at the work area's corner; the layout scales
with the window. Where SDL cannot say (the dummy driver of the tests, an SDL build pygame
does not bundle), the window is left as asked. ``--fullscreen`` takes the whole screen.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import glob
import os
from dataclasses import dataclass

import pygame

__all__ = ["DisplayError", "check_display", "open_window", "fitted", "Fit"]


class DisplayError(ValueError):
    """No usable display (a stale DISPLAY, a display number that does not exist)."""


def check_display() -> None:
    """DisplayError when SDL fell back to a driver without a visible window (a stale
    DISPLAY with no X server behind it gives the offscreen driver) unless that driver
    was asked for (SDL_VIDEODRIVER=dummy in tests and screenshots)."""
    driver = pygame.display.get_driver()
    if driver in ("offscreen", "dummy") and os.environ.get("SDL_VIDEODRIVER", "") != driver:
        where = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or "(none)"
        pygame.display.quit()
        raise DisplayError(f"cannot open the display {where!r}: SDL fell back to its "
                           f"{driver!r} driver, so no window would be visible; is the X "
                           "server running, and is DISPLAY right?")


@dataclass(frozen=True)
class Fit:
    """A window size and position that fit the work area, and why it changed."""

    size: tuple[int, int]
    position: tuple[int, int]
    note: str


def fitted(size: tuple[int, int], work_area: tuple[int, int, int, int],
           borders: tuple[int, int, int, int]) -> Fit | None:
    """The window's client size and position so that it and its decorations fit the
    ``work_area`` (x, y, w, h); None when ``size`` already fits. ``borders`` are the
    decorations (top, left, bottom, right) in pixels."""
    x, y, w, h = work_area
    top, left, bottom, right = borders
    room = (w - left - right, h - top - bottom)
    if size[0] <= room[0] and size[1] <= room[1]:
        return None
    new = (min(size[0], room[0]), min(size[1], room[1]))
    note = (f"window {new[0]}x{new[1]} instead of {size[0]}x{size[1]}: the screen's work "
            f"area is {w}x{h} and the window manager's frame takes {left + right}x"
            f"{top + bottom} px (--fullscreen uses the whole screen)")
    return Fit(new, (x + left, y + top), note)


class _Rect(ctypes.Structure):
    _fields_ = [("x", ctypes.c_int), ("y", ctypes.c_int), ("w", ctypes.c_int),
                ("h", ctypes.c_int)]


@functools.lru_cache(maxsize=1)
def _sdl():
    """The SDL2 library pygame loaded (its bundled copy, else the system's), or None."""
    here = os.path.dirname(pygame.__file__)
    paths = sorted(glob.glob(os.path.join(here, "..", "pygame.libs", "libSDL2-2*.so*")))
    paths += [p for p in [ctypes.util.find_library("SDL2")] if p]
    for path in paths:
        try:
            return ctypes.CDLL(path)
        except OSError:
            continue
    return None


def _display_window(lib):
    """pygame's display window as an SDL_Window pointer (the window with the highest id:
    SDL numbers windows as they are made, and pygame has one), or None. Found through
    the C library only: a ``pygame._sdl2.video.Window`` wrapper freed after the display
    is closed segfaulted the next session's garbage collection."""
    lib.SDL_GetWindowFromID.restype = ctypes.c_void_p
    lib.SDL_GetWindowFromID.argtypes = [ctypes.c_uint32]
    for window_id in range(4096, 0, -1):
        window = lib.SDL_GetWindowFromID(window_id)
        if window:
            return ctypes.c_void_p(window)
    return None


def _work_area_and_borders(display: int):
    """((x, y, w, h), (top, left, bottom, right)) from SDL, or None where it cannot say
    (the dummy and offscreen drivers have no screen or frame: nothing is asked)."""
    if pygame.display.get_driver() in ("dummy", "offscreen"):
        return None
    try:
        lib = _sdl()
        if lib is None:
            return None
        area = _Rect()
        if lib.SDL_GetDisplayUsableBounds(display, ctypes.byref(area)) != 0:
            return None
        window = _display_window(lib)
        if window is None:
            return None
        sides = [ctypes.c_int() for _ in range(4)]
        if lib.SDL_GetWindowBordersSize(window, *(ctypes.byref(v) for v in sides)) != 0:
            return None
        return (area.x, area.y, area.w, area.h), tuple(v.value for v in sides)
    except Exception:                   # noqa: BLE001 - a window as asked is still fine
        return None


def _move_window(position: tuple[int, int]) -> None:
    """Put the display window's top-left at ``position`` (where SDL can)."""
    lib = _sdl()
    window = _display_window(lib) if lib is not None else None
    if window is not None:
        lib.SDL_SetWindowPosition(window, int(position[0]), int(position[1]))


def open_window(size: tuple[int, int], fullscreen: bool, display: int, caption: str,
                probe=_work_area_and_borders) -> tuple[pygame.Surface, str]:
    """Check the display, open the window (resizable) and fit it to the work area.

    Returns the display surface and a note ("" unless the window was made smaller).
    ``probe(display)`` gives the work area and borders (injectable for tests)."""
    pygame.display.init()
    check_display()
    n_displays = pygame.display.get_num_displays()
    if not (isinstance(display, int) and 0 <= display < n_displays):
        pygame.display.quit()
        raise DisplayError(f"--display {display!r}: this machine has {n_displays} display(s), "
                           f"numbered 0 to {n_displays - 1}")
    flags = pygame.RESIZABLE | (pygame.FULLSCREEN if fullscreen else 0)
    if fullscreen:
        size = pygame.display.get_desktop_sizes()[display]
    screen = pygame.display.set_mode(size, flags, display=display)
    pygame.display.set_caption(caption)
    note = ""
    if not fullscreen:
        pygame.event.pump()                 # let the window manager frame the window
        known = probe(display)
        fit = fitted(tuple(size), *known) if known else None
        if fit is not None:
            screen = pygame.display.set_mode(fit.size, flags, display=display)
            try:
                _move_window(fit.position)
            except Exception:               # noqa: BLE001 - the size is what matters
                pass
            note = fit.note
    return screen, note
