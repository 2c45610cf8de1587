"""Bridge instruments drawn with pygame at any size: gyro-compass repeater, helm wheel,
rudder-angle indicator, rate-of-turn indicator, forward view, status line.

Every function draws into ``rect`` of ``surface`` from plain numbers in degrees (the
screen is an edge: degrees here). Text surfaces are cached per (text, size, colour),
so a frame costs lines and blits, not font rendering.
"""

from __future__ import annotations

import math
from functools import lru_cache

import pygame

__all__ = ["COLORS", "text", "draw_compass", "draw_wheel", "draw_rudder_indicator",
           "draw_rot_indicator", "draw_forward_view", "draw_status", "LANDMARKS"]

COLORS = {
    "bg": (18, 22, 30), "panel": (32, 38, 50), "face": (238, 236, 226), "ink": (20, 20, 20),
    "white": (240, 240, 240), "dim": (150, 155, 165), "port": (210, 40, 40),
    "stbd": (30, 170, 70), "course": (230, 60, 40), "lubber": (250, 200, 40),
    "sky": (120, 170, 215), "sky_top": (60, 110, 175), "sea": (30, 70, 110),
    "sea_far": (55, 95, 130), "land": (60, 75, 60), "wheel": (120, 80, 40),
}

LANDMARKS = (  # bearing (deg true), kind, size - distant objects that sweep with the heading
    (-35.0, "island", 1.0), (-8.0, "lighthouse", 1.0), (12.0, "island", 0.6),
    (40.0, "ship", 0.8), (75.0, "island", 1.3), (120.0, "lighthouse", 0.9),
    (170.0, "island", 1.0), (215.0, "ship", 0.7), (260.0, "island", 0.8), (300.0, "island", 1.1),
)


@lru_cache(maxsize=2048)
def _render(msg: str, size: int, color: tuple, bold: bool) -> pygame.Surface:
    font = _font(size, bold)
    return font.render(msg, True, color)


@lru_cache(maxsize=64)
def _font(size: int, bold: bool) -> pygame.font.Font:
    f = pygame.font.Font(None, max(size, 8))
    f.set_bold(bold)
    return f


def text(surface, msg: str, pos, size: int, color=COLORS["white"], anchor="center",
         bold=False) -> pygame.Rect:
    """Blit cached text with its ``anchor`` (a pygame.Rect attribute) at ``pos``."""
    img = _render(str(msg), int(size), tuple(color), bold)
    r = img.get_rect(**{anchor: (int(pos[0]), int(pos[1]))})
    surface.blit(img, r)
    return r


def _polar(c, r, deg):
    """Point at radius r, bearing deg (clockwise from up) from centre c."""
    a = math.radians(deg)
    return (c[0] + r * math.sin(a), c[1] - r * math.cos(a))


def draw_compass(surface, rect: pygame.Rect, heading_deg: float, course_deg: float) -> None:
    """Gyro-compass repeater: the card turns so the heading is under the lubber line
    (top); graduations every 5 deg, numerals every 30 deg, the ordered-course mark in
    red, and a digital heading readout."""
    c = rect.center
    R = min(rect.w, rect.h) * 0.45
    pygame.draw.circle(surface, COLORS["panel"], c, int(R * 1.06))
    pygame.draw.circle(surface, COLORS["face"], c, int(R))
    fs = max(12, int(R * 0.16))
    for d in range(0, 360, 5):
        ang = d - heading_deg
        long = d % 10 == 0
        r0 = R * (0.84 if long else 0.9)
        pygame.draw.line(surface, COLORS["ink"], _polar(c, r0, ang), _polar(c, R * 0.98, ang),
                         2 if long else 1)
        if d % 30 == 0:
            label = {0: "N", 90: "E", 180: "S", 270: "W"}.get(d, f"{d // 10:02d}")
            text(surface, label, _polar(c, R * 0.68, ang), fs,
                 COLORS["port"] if d == 0 else COLORS["ink"], bold=True)
    ang = course_deg - heading_deg
    tip = _polar(c, R * 0.99, ang)
    pygame.draw.polygon(surface, COLORS["course"], [tip, _polar(c, R * 0.82, ang - 4),
                                                    _polar(c, R * 0.82, ang + 4)])
    top = (c[0], c[1] - R * 1.04)
    pygame.draw.polygon(surface, COLORS["lubber"], [(top[0], top[1] + R * 0.16),
                                                     (top[0] - R * 0.06, top[1]),
                                                     (top[0] + R * 0.06, top[1])])
    box = pygame.Rect(0, 0, R * 0.78, R * 0.3)
    box.center = c
    pygame.draw.rect(surface, COLORS["ink"], box, border_radius=4)
    text(surface, f"{heading_deg % 360:05.1f}°", box.center, int(R * 0.22), COLORS["lubber"],
         bold=True)
    text(surface, f"course {course_deg % 360:05.1f}°", (c[0], c[1] + R * 0.3), int(R * 0.12),
         COLORS["course"])


def draw_wheel(surface, rect: pygame.Rect, helm_deg: float, helm_max_deg: float = 35.0) -> None:
    """Helm wheel turned in proportion to the helm command (full helm = 1.5 turns of
    the spokes shown as +-270 deg), with a helm readout."""
    c = (rect.centerx, rect.top + rect.h * 0.45)
    R = min(rect.w, rect.h) * 0.33
    turn = 270.0 * helm_deg / helm_max_deg
    pygame.draw.circle(surface, COLORS["wheel"], c, int(R), max(3, int(R * 0.09)))
    for k in range(8):
        ang = turn + 45 * k
        pygame.draw.line(surface, COLORS["wheel"], c, _polar(c, R * 1.18, ang), max(2, int(R * 0.05)))
        pygame.draw.circle(surface, COLORS["wheel"], [int(v) for v in _polar(c, R * 1.18, ang)],
                           max(3, int(R * 0.06)))
    pygame.draw.circle(surface, COLORS["wheel"], c, int(R * 0.16))
    pygame.draw.circle(surface, COLORS["lubber"], [int(v) for v in _polar(c, R * 1.18, turn)],
                       max(3, int(R * 0.06)))
    side = "STBD" if helm_deg > 0.05 else ("PORT" if helm_deg < -0.05 else "MID")
    col = COLORS["stbd"] if helm_deg > 0.05 else (COLORS["port"] if helm_deg < -0.05 else COLORS["white"])
    text(surface, f"helm {abs(helm_deg):4.1f}° {side}", (c[0], rect.bottom - 4), int(R * 0.2),
         col, anchor="midbottom", bold=True)


def draw_rudder_indicator(surface, rect: pygame.Rect, commanded_deg: float, actual_deg: float,
                          max_deg: float = 35.0) -> None:
    """Rudder-angle indicator: arc from 35 port (red) to 35 starboard (green), needle =
    actual rudder, hollow marker = commanded rudder."""
    c = (rect.centerx, rect.top + rect.h * 0.85)
    R = min(rect.w * 0.48, rect.h * 0.8)
    span = 70.0

    def at(deg, r):
        return _polar(c, r, span * deg / max_deg)   # 0 deg straight up

    for d in range(-35, 36, 5):
        col = COLORS["port"] if d < 0 else (COLORS["stbd"] if d > 0 else COLORS["white"])
        long = d % 10 == 0 if abs(d) != 35 else True
        pygame.draw.line(surface, col, at(d, R * (0.82 if long else 0.88)), at(d, R), 3 if long else 2)
        if d % 10 == 0 or abs(d) == 35:
            text(surface, f"{abs(d)}", at(d, R * 0.7), max(10, int(R * 0.12)), col)
    pygame.draw.polygon(surface, COLORS["lubber"], [at(commanded_deg, R * 1.04),
                                                     at(commanded_deg - 2.2, R * 1.16),
                                                     at(commanded_deg + 2.2, R * 1.16)], 2)
    pygame.draw.line(surface, COLORS["white"], c, at(actual_deg, R * 0.95), max(3, int(R * 0.035)))
    pygame.draw.circle(surface, COLORS["white"], c, max(4, int(R * 0.05)))
    text(surface, "PORT", (rect.left + 4, rect.top + 2), max(10, int(R * 0.13)), COLORS["port"],
         anchor="topleft", bold=True)
    text(surface, "STBD", (rect.right - 4, rect.top + 2), max(10, int(R * 0.13)), COLORS["stbd"],
         anchor="topright", bold=True)
    text(surface, f"rudder {actual_deg:+5.1f}°  (ordered {commanded_deg:+5.1f}°)",
         (rect.centerx, rect.bottom - 2), max(10, int(R * 0.12)), COLORS["white"], anchor="midbottom")


def draw_rot_indicator(surface, rect: pygame.Rect, rate_degpm: float, range_degpm: float = 60.0) -> None:
    """Rate-of-turn indicator in deg/min: a horizontal scale, port to the left in red,
    starboard to the right in green, a bar from zero to the present rate, digital value."""
    pygame.draw.rect(surface, COLORS["panel"], rect, border_radius=6)
    inner = rect.inflate(-rect.w * 0.1, -rect.h * 0.45)
    inner.top = rect.top + rect.h * 0.18
    mid = inner.centerx
    half = inner.w / 2
    v = max(-range_degpm, min(range_degpm, rate_degpm))
    x = mid + half * v / range_degpm
    col = COLORS["stbd"] if v > 0 else COLORS["port"]
    bar = pygame.Rect(min(mid, x), inner.top, abs(x - mid), inner.h)
    pygame.draw.rect(surface, col, bar)
    pygame.draw.rect(surface, COLORS["white"], inner, 1)
    fs = max(10, int(rect.h * 0.14))
    for k in range(-3, 4):
        xx = mid + half * k / 3
        pygame.draw.line(surface, COLORS["white"], (xx, inner.bottom), (xx, inner.bottom + rect.h * 0.06), 2)
        text(surface, f"{abs(k) * range_degpm / 3:.0f}", (xx, inner.bottom + rect.h * 0.08), fs,
             COLORS["dim"], anchor="midtop")
    side = "STBD" if rate_degpm > 0.5 else ("PORT" if rate_degpm < -0.5 else "")
    text(surface, f"RATE OF TURN {abs(rate_degpm):5.1f} °/min {side}", (rect.centerx, rect.top + 3),
         fs, COLORS["white"], anchor="midtop", bold=True)


def draw_forward_view(surface, rect: pygame.Rect, heading_deg: float, fov_deg: float = 60.0,
                      t: float = 0.0) -> None:
    """The view over the bow: sky, sea and distant landmarks at fixed bearings that sweep
    across as the heading changes; a bow and a bearing strip for orientation."""
    horizon = rect.top + rect.h * 0.55
    pygame.draw.rect(surface, COLORS["sky"], (rect.left, rect.top, rect.w, horizon - rect.top))
    pygame.draw.rect(surface, COLORS["sky_top"], (rect.left, rect.top, rect.w, (horizon - rect.top) * 0.35))
    pygame.draw.rect(surface, COLORS["sea"], (rect.left, horizon, rect.w, rect.bottom - horizon))
    px = rect.w / fov_deg
    # wave streaks at fixed bearings and ranges, so that yaw is seen in the sea too
    for k in range(36):
        b = k * 10.0
        for row, (depth, length) in enumerate(((0.15, 0.6), (0.4, 1.0), (0.75, 1.6))):
            rel = ((b + row * 3.7 - heading_deg + 180) % 360) - 180
            if abs(rel) < fov_deg / 2 + 5:
                x = rect.centerx + rel * px
                y = horizon + (rect.bottom - horizon) * depth
                w = px * length * (1 + depth)
                pygame.draw.line(surface, COLORS["sea_far"], (x - w, y), (x + w, y), 2)
    for bearing, kind, size in LANDMARKS:
        rel = ((bearing - heading_deg + 180) % 360) - 180
        if abs(rel) > fov_deg / 2 + 10:
            continue
        x = rect.centerx + rel * px
        h = rect.h * 0.08 * size
        if kind == "island":
            pts = [(x - 4 * h, horizon), (x - 2 * h, horizon - 0.6 * h), (x - 0.5 * h, horizon - h),
                   (x + 1.5 * h, horizon - 0.7 * h), (x + 4 * h, horizon)]
            pygame.draw.polygon(surface, COLORS["land"], pts)
        elif kind == "lighthouse":
            pygame.draw.rect(surface, COLORS["white"], (x - 0.15 * h, horizon - 1.6 * h, 0.3 * h, 1.6 * h))
            pygame.draw.rect(surface, COLORS["port"], (x - 0.15 * h, horizon - 1.1 * h, 0.3 * h, 0.3 * h))
            pygame.draw.circle(surface, COLORS["lubber"], (int(x), int(horizon - 1.7 * h)), max(2, int(0.2 * h)))
        else:
            pygame.draw.polygon(surface, (70, 70, 80), [(x - 1.5 * h, horizon - 0.3 * h), (x + 1.5 * h, horizon - 0.3 * h),
                                                        (x + 1.2 * h, horizon), (x - 1.2 * h, horizon)])
            pygame.draw.rect(surface, (90, 90, 100), (x - 0.3 * h, horizon - 0.8 * h, 0.6 * h, 0.5 * h))
    pygame.draw.line(surface, COLORS["white"], (rect.left, horizon), (rect.right, horizon), 1)
    # bearing strip
    fs = max(10, int(rect.h * 0.05))
    for d in range(0, 360, 10):
        rel = ((d - heading_deg + 180) % 360) - 180
        if abs(rel) <= fov_deg / 2:
            x = rect.centerx + rel * px
            pygame.draw.line(surface, COLORS["white"], (x, rect.top), (x, rect.top + rect.h * 0.03), 1)
            if d % 30 == 0:
                text(surface, f"{d:03d}", (x, rect.top + rect.h * 0.035), fs, COLORS["white"], anchor="midtop")
    bow = [(rect.centerx, horizon + rect.h * 0.12), (rect.centerx - rect.w * 0.18, rect.bottom),
           (rect.centerx + rect.w * 0.18, rect.bottom)]
    pygame.draw.polygon(surface, (45, 45, 50), bow)
    pygame.draw.line(surface, COLORS["lubber"], (rect.centerx, horizon + rect.h * 0.12),
                     (rect.centerx, horizon - rect.h * 0.04), 2)


def draw_status(surface, rect: pygame.Rect, left: str, right: str, alert: str = "") -> None:
    pygame.draw.rect(surface, COLORS["panel"], rect)
    fs = max(12, int(rect.h * 0.6))
    text(surface, left, (rect.left + 10, rect.centery), fs, COLORS["white"], anchor="midleft")
    text(surface, right, (rect.right - 10, rect.centery), fs, COLORS["white"], anchor="midright")
    if alert:
        text(surface, alert, rect.center, fs, COLORS["lubber"], bold=True)
