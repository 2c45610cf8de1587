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

__all__ = ["Calibration", "calibration_file", "load_calibration", "save_calibration",
           "calibrate"]


def calibration_file() -> Path:
    base = os.environ.get("SHIPHANDLING_CONFIG") or Path.home() / ".config" / "shiphandling"
    return Path(base) / "joysticks.json"


@dataclass(frozen=True)
class Calibration:
    """Raw axis values at centre and full left/right, and the dead zone (fraction)."""

    center: float = 0.0
    left: float = -1.0
    right: float = 1.0
    dead_zone: float = 0.02

    def normalise(self, raw: float) -> float:
        """Raw axis value to [-1, 1] (negative = port), dead zone removed."""
        if raw >= self.center:
            x = (raw - self.center) / max(self.right - self.center, 1e-9)
        else:
            x = (raw - self.center) / max(self.center - self.left, 1e-9)
        if abs(x) < self.dead_zone:
            return 0.0
        x = math.copysign((abs(x) - self.dead_zone) / (1 - self.dead_zone), x)
        return max(-1.0, min(1.0, x))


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




def calibrate(joystick, path: Path | None = None, clock=time.monotonic) -> Calibration:
    """Interactive calibration screen: centre, full left, full right (SPACE each)."""
    screen = pygame.display.get_surface()
    steps = ["centre the wheel", "turn fully LEFT (port)", "turn fully RIGHT (starboard)"]
    values = []
    while len(values) < 3:
        for ev in pygame.event.get():
            if ev.type == pygame.KEYDOWN and ev.key == pygame.K_SPACE and len(values) < 3:
                values.append(float(joystick.get_axis(0)))
            elif ev.type == pygame.KEYDOWN and ev.key == pygame.K_ESCAPE:
                return load_calibration(joystick.get_name(), path)
        if len(values) == 3:
            break
        w, h = screen.get_size()
        screen.fill(COLORS["bg"])
        text(screen, f"Calibrating {joystick.get_name()}", (w / 2, h * 0.25), int(h * 0.06), bold=True)
        text(screen, f"{steps[len(values)]}, then press SPACE", (w / 2, h * 0.45), int(h * 0.045))
        text(screen, f"axis 0 = {joystick.get_axis(0):+.3f}", (w / 2, h * 0.6), int(h * 0.045),
             COLORS["lubber"])
        pygame.display.flip()
    cal = Calibration(center=values[0], left=values[1], right=values[2])
    save_calibration(joystick.get_name(), cal, path)
    return cal
