"""Joystick calibration: centre, full left, full right and dead zone per device name,
stored in a JSON file (default ``~/.config/shiphandling/joysticks.json``, or
``$SHIPHANDLING_CONFIG/joysticks.json``), and the interactive calibration screen."""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import pygame

from ..drawing.instruments import COLORS, text

__all__ = ["Calibration", "CalibrationError", "calibration_file", "load_calibration",
           "save_calibration", "calibrate", "calibration_from"]


def calibration_file() -> Path:
    base = os.environ.get("SHIPHANDLING_CONFIG") or Path.home() / ".config" / "shiphandling"
    return Path(base) / "joysticks.json"


@dataclass(frozen=True)
class Calibration:
    """Raw axis values at centre and full left/right, the dead zone (fraction of half
    travel) and whether the axis runs the other way (``invert``: raw values fall to
    starboard). With ``invert`` the raw values are negated before the rest applies."""

    center: float = 0.0
    left: float = -1.0
    right: float = 1.0
    dead_zone: float = 0.02
    invert: bool = False

    def normalise(self, raw: float) -> float:
        """Raw axis value to [-1, 1] (negative = port), dead zone removed."""
        sign = -1.0 if self.invert else 1.0
        raw, center = sign * raw, sign * self.center
        left, right = sorted((sign * self.left, sign * self.right))
        if raw >= center:
            x = (raw - center) / max(right - center, 1e-9)
        else:
            x = (raw - center) / max(center - left, 1e-9)
        if abs(x) < self.dead_zone:
            return 0.0
        x = math.copysign((abs(x) - self.dead_zone) / (1 - self.dead_zone), x)
        return max(-1.0, min(1.0, x))


class CalibrationError(ValueError):
    """The measured positions do not make a usable axis (the message says why)."""


REST_S = 2.0
"""How long the resting axis is sampled for its centre and noise."""
MIN_TRAVEL = 0.2
"""Smallest raw travel between full left and full right that is accepted."""


def calibration_from(rest: list[float], left: float, right: float) -> Calibration:
    """A calibration from resting samples and the two end positions: the centre is the
    resting mean; the dead zone is 3 x the resting noise (peak-to-mean) over the half
    travel, at least 2 % and at most 20 %. CalibrationError when left and right are not
    on either side of the centre, or barely apart; a reversed axis (left above right)
    is returned with ``invert`` set, for the person to confirm."""
    if not rest:
        raise CalibrationError("no resting samples")
    center = sum(rest) / len(rest)
    noise = max(abs(v - center) for v in rest)
    if abs(right - left) < MIN_TRAVEL:
        raise CalibrationError(f"full left ({left:+.3f}) and full right ({right:+.3f}) are "
                               "barely apart: turn the wheel all the way each time")
    invert = left > right
    lo, hi = (right, left) if invert else (left, right)
    if not lo < center < hi:
        raise CalibrationError(f"the centre ({center:+.3f}) is not between full left "
                               f"({left:+.3f}) and full right ({right:+.3f})")
    half = min(center - lo, hi - center)
    dead = min(0.2, max(0.02, 3.0 * noise / max(half, 1e-9)))
    return Calibration(center=center, left=left, right=right, dead_zone=dead, invert=invert)


def load_calibration(name: str, path: Path | None = None) -> Calibration:
    path = path or calibration_file()
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        return Calibration(**data[name])
    except (FileNotFoundError, KeyError, json.JSONDecodeError, TypeError):
        return Calibration()


def save_calibration(name: str, cal: Calibration, path: Path | None = None) -> Path:
    path = Path(path or calibration_file())
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (FileNotFoundError, json.JSONDecodeError):
        data = {}
    data[name] = asdict(cal)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2), encoding="utf-8")
    os.replace(tmp, path)
    return path




def calibrate(joystick, path: Path | None = None, clock=time.monotonic,
              axis: int = 0) -> Calibration:
    """Interactive calibration screen. 1: let go - the resting axis is sampled for
    :data:`REST_S` (its mean is the centre, its noise sets the dead zone); 2: full left,
    SPACE; 3: full right, SPACE. A reversed axis asks for I (invert) or R (redo);
    impossible positions say why and start again. ESC or closing the window keeps the
    stored calibration. Saves and returns the new one."""
    screen = pygame.display.get_surface()
    old = load_calibration(joystick.get_name(), path)
    rest: list[float] = []
    ends: list[float] = []
    t_rest = None
    problem = ""
    pending = None
    while True:
        for ev in pygame.event.get():
            if ev.type == pygame.QUIT or (ev.type == pygame.KEYDOWN and ev.key == pygame.K_ESCAPE):
                return old
            if ev.type != pygame.KEYDOWN:
                continue
            if pending is not None:
                if ev.key == pygame.K_i:
                    save_calibration(joystick.get_name(), pending, path)
                    return pending
                if ev.key == pygame.K_r:
                    pending, rest, ends, t_rest = None, [], [], None
            elif ev.key == pygame.K_SPACE:
                if t_rest is None and not rest:
                    t_rest = clock()
                elif len(rest) and t_rest is None and len(ends) < 2:
                    ends.append(float(joystick.get_axis(axis)))
        if t_rest is not None:
            rest.append(float(joystick.get_axis(axis)))
            if clock() - t_rest >= REST_S:
                t_rest = None
        if len(ends) == 2 and pending is None:
            try:
                cal = calibration_from(rest, ends[0], ends[1])
            except CalibrationError as exc:
                problem = f"{exc}; let's start again"
                rest, ends = [], []
                continue
            if not cal.invert:
                save_calibration(joystick.get_name(), cal, path)
                return cal
            pending = cal
        _draw_calibration(screen, joystick, axis, rest, ends, t_rest, pending, problem)


def _draw_calibration(screen, joystick, axis, rest, ends, t_rest, pending, problem) -> None:
    w, h = screen.get_size()
    screen.fill(COLORS["bg"])
    big, mid = max(24, int(h * 0.06)), max(20, int(h * 0.04))
    text(screen, f"Calibrating {joystick.get_name()}", (w / 2, h * 0.2), big, bold=True)
    if pending is not None:
        msg = ("This axis runs the other way round (full left reads higher than full right). "
               "I = invert it   R = redo")
    elif t_rest is not None:
        msg = "measuring the resting position: do not touch the wheel ..."
    elif not rest:
        msg = "let go of the wheel, then press SPACE"
    else:
        msg = ["turn fully LEFT (port), then press SPACE",
               "turn fully RIGHT (starboard), then press SPACE"][len(ends)]
    text(screen, msg, (w / 2, h * 0.42), mid)
    text(screen, f"axis {axis} = {joystick.get_axis(axis):+.3f}", (w / 2, h * 0.56), mid,
         COLORS["lubber"])
    if problem:
        text(screen, problem, (w / 2, h * 0.68), mid, COLORS["alert"])
    text(screen, "ESC keeps the stored calibration", (w / 2, h * 0.85), mid, COLORS["dim"])
    pygame.display.flip()
