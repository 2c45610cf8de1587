"""Bridge instruments drawn with pygame at any size: gyro-compass repeater, magnified
heading-error indicator with a rate-of-turn trend, helm wheel, rudder-angle indicator,
rate-of-turn indicator, forward view with a bearing strip and a moving sea, status line.

Colours follow bridge conventions (after OpenBridge): red is port and green starboard
only; every set-point (ordered course, ordered rudder) is the one set-point colour,
cyan; own heading and the lubber line are yellow; warnings and cues are orange; north
is not coloured. Every function draws into ``rect`` of ``surface`` from plain numbers in
degrees (the screen is an edge). No text is smaller than :func:`min_text` (2.5 % of the
window height, set by the station each frame). Text surfaces are cached per (text,
size, colour), so a frame costs lines and blits, not font rendering.
"""

from __future__ import annotations

import math
from functools import lru_cache

import pygame

from shiphandling.sim.units import wrap_deg

__all__ = ["COLORS", "text", "static_layer", "draw_compass", "draw_wheel", "draw_rudder_indicator",
           "draw_rot_indicator", "draw_forward_view", "draw_status", "draw_heading_error",
           "draw_banner", "LANDMARKS", "set_min_text", "min_text"]

COLORS = {
    "bg": (18, 22, 30), "panel": (32, 38, 50), "face": (238, 236, 226), "ink": (20, 20, 20),
    "white": (240, 240, 240), "dim": (165, 170, 180), "port": (210, 40, 40),
    "stbd": (30, 170, 70), "setpoint": (0, 200, 230), "lubber": (250, 200, 40),
    "alert": (255, 150, 40),
    "sky": (120, 170, 215), "sky_top": (60, 110, 175), "sea": (30, 70, 110),
    "sea_far": (55, 95, 130), "foam": (190, 210, 225), "land": (60, 75, 60),
    "wheel": (150, 105, 60),
}

_MIN_TEXT = [12]


_LAYERS: dict = {}


def static_layer(surface, name: str, rect: pygame.Rect, paint, *key, background=None) -> None:
    """Blit the unchanging part of an instrument at ``rect``: ``paint(layer, local_rect)``
    draws it once per (name, size, key) into a cached opaque surface filled with
    ``background`` (default: the screen's), so a frame costs one plain blit instead of
    the panel, its graduations and labels."""
    k = (name, rect.size, _MIN_TEXT[0], key, background)
    layer = _LAYERS.get(k)
    if layer is None:
        if len(_LAYERS) > 256:
            _LAYERS.clear()
        layer = pygame.Surface(rect.size, 0, surface)
        layer.fill(background or COLORS["bg"])
        paint(layer, pygame.Rect(0, 0, *rect.size))
        _LAYERS[k] = layer
    surface.blit(layer, rect.topleft)


def set_min_text(window_h: int) -> None:
    """Make 2.5 % of the window height the smallest text size."""
    _MIN_TEXT[0] = max(12, int(round(window_h * 0.025)))


def min_text() -> int:
    return _MIN_TEXT[0]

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


def _forget_fonts() -> None:
    """pygame.quit() frees every Font: the caches must not hand them out again (a stale
    Font segfaults on its next render)."""
    _render.cache_clear()
    _font.cache_clear()
    _LAYERS.clear()


pygame.register_quit(_forget_fonts)


def text(surface, msg: str, pos, size: int, color=COLORS["white"], anchor="center",
         bold=False) -> pygame.Rect:
    """Blit cached text with its ``anchor`` (a pygame.Rect attribute) at ``pos``."""
    img = _render(str(msg), max(int(size), _MIN_TEXT[0]), tuple(color), bold)
    r = img.get_rect(**{anchor: (int(pos[0]), int(pos[1]))})
    surface.blit(img, r)
    return r


def _polar(c, r, deg):
    """Point at radius r, bearing deg (clockwise from up) from centre c."""
    a = math.radians(deg)
    return (c[0] + r * math.sin(a), c[1] - r * math.cos(a))


def draw_compass(surface, rect: pygame.Rect, heading_deg: float, course_deg: float) -> None:
    """Gyro-compass repeater: the card turns so the heading is under the lubber line
    (top, yellow, inside the card); graduations every 5 deg, numerals every 30 deg; the
    ordered course is a cyan bug on the bezel outside the card, so it stays visible when
    the ship is on course; digital heading and ordered course below the centre."""
    c = rect.center
    R = min(rect.w, rect.h) * 0.42
    pygame.draw.circle(surface, COLORS["panel"], c, int(R * 1.16))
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
            text(surface, label, _polar(c, R * 0.68, ang), fs, COLORS["ink"], bold=True)
    ang = course_deg - heading_deg
    bug = [_polar(c, R * 1.02, ang), _polar(c, R * 1.14, ang - 5), _polar(c, R * 1.14, ang + 5)]
    pygame.draw.polygon(surface, COLORS["setpoint"], bug)
    pygame.draw.line(surface, COLORS["lubber"], (c[0], c[1] - R * 0.99), (c[0], c[1] - R * 0.62),
                     max(3, int(R * 0.03)))
    box = pygame.Rect(0, 0, R * 0.86, R * 0.32)
    box.center = c
    pygame.draw.rect(surface, COLORS["ink"], box, border_radius=4)
    text(surface, f"{heading_deg % 360:05.1f}°", box.center, int(R * 0.24), COLORS["lubber"],
         bold=True)
    text(surface, f"ordered {course_deg % 360:05.1f}°", (c[0], c[1] + R * 0.33), int(R * 0.13),
         (0, 110, 140), bold=True)


def _heading_error_bar(rect: pygame.Rect) -> pygame.Rect:
    return pygame.Rect(rect.left + rect.w * 0.06, rect.top + rect.h * 0.42, rect.w * 0.88,
                       rect.h * 0.18)


def draw_heading_error(surface, rect: pygame.Rect, error_deg: float, rate_degps: float,
                       range_deg: float = 10.0, predict_s: float = 10.0) -> None:
    """Magnified heading error: where the ordered course lies from the heading, on a
    +-``range_deg`` scale with 1 deg graduations (right = to starboard, steer right to
    bring it to the centre), a cyan marker for now and an open marker with a line for
    where it will be in ``predict_s`` at the present rate of turn."""
    fs = max(12, int(rect.h * 0.17))

    def paint(layer, r):
        pygame.draw.rect(layer, COLORS["panel"], r, border_radius=6)
        bar = _heading_error_bar(r)
        pygame.draw.rect(layer, (44, 52, 66), bar)
        mid, half = bar.centerx, bar.w / 2
        for d in range(-int(range_deg), int(range_deg) + 1):
            xx = mid + half * d / range_deg
            tall = d % 5 == 0
            col = COLORS["white"] if d == 0 else (COLORS["port"] if d < 0 else COLORS["stbd"])
            pygame.draw.line(layer, col, (xx, bar.top - (bar.h * 0.6 if tall else bar.h * 0.25)),
                             (xx, bar.bottom), 3 if d == 0 else (2 if tall else 1))
            if tall:
                text(layer, f"{abs(d)}", (xx, bar.bottom + 2), fs, COLORS["dim"], anchor="midtop")
        text(layer, "PORT", (bar.left, r.bottom - 3), fs, COLORS["port"], anchor="bottomleft",
             bold=True)
        # the legend of the predictor: the marker itself, then what it means (the words
        # "circle: in 10 s" alone were cryptic)
        radius = max(4, int(fs * 0.3))
        label = text(layer, f"{predict_s:.0f} s ahead", (r.centerx + radius + 3, r.bottom - 3),
                     fs, COLORS["dim"], anchor="midbottom")
        pygame.draw.circle(layer, COLORS["setpoint"], (label.left - radius - 4, label.centery),
                           radius, 2)
        text(layer, "STBD", (bar.right, r.bottom - 3), fs, COLORS["stbd"], anchor="bottomright",
             bold=True)

    static_layer(surface, "heading_error", rect, paint, range_deg, predict_s)
    bar = _heading_error_bar(rect)
    mid, half = bar.centerx, bar.w / 2

    def x_of(v):
        return mid + half * max(-range_deg, min(range_deg, v)) / range_deg

    predicted = error_deg - rate_degps * predict_s
    xn, xp = x_of(error_deg), x_of(predicted)
    y = bar.centery
    pygame.draw.line(surface, COLORS["setpoint"], (xn, y), (xp, y), 3)
    pygame.draw.circle(surface, COLORS["setpoint"], (int(xp), int(y)), max(5, int(bar.h * 0.45)), 2)
    pygame.draw.polygon(surface, COLORS["setpoint"],
                        [(xn, bar.top - bar.h * 0.2), (xn - bar.h * 0.6, bar.bottom + bar.h * 0.2),
                         (xn + bar.h * 0.6, bar.bottom + bar.h * 0.2)])
    side = "to starboard" if error_deg > 0.05 else ("to port" if error_deg < -0.05 else "")
    off = "" if abs(error_deg) <= range_deg else " (off scale)"
    text(surface, f"ORDERED COURSE {abs(error_deg):.1f}° {side}{off}",
         (rect.centerx, rect.top + 4), fs, COLORS["white"], anchor="midtop", bold=True)


def draw_wheel(surface, rect: pygame.Rect, helm_deg: float, helm_max_deg: float = 35.0) -> None:
    """Helm wheel turned in proportion to the helm command (full helm = 1.5 turns of
    the spokes shown as +-270 deg), with a helm readout."""
    c = (rect.centerx, rect.top + rect.h * 0.45)
    R = min(rect.w, rect.h) * 0.31
    turn = 270.0 * helm_deg / helm_max_deg
    pygame.draw.circle(surface, COLORS["wheel"], c, int(R), max(3, int(R * 0.09)))
    for k in range(8):
        ang = turn + 45 * k
        pygame.draw.line(surface, COLORS["wheel"], c, _polar(c, R * 1.18, ang), max(2, int(R * 0.05)))
        pygame.draw.circle(surface, COLORS["wheel"], [int(v) for v in _polar(c, R * 1.18, ang)],
                           max(3, int(R * 0.06)))
    pygame.draw.circle(surface, COLORS["wheel"], c, int(R * 0.16))
    pygame.draw.circle(surface, COLORS["lubber"], [int(v) for v in _polar(c, R * 1.18, turn)],
                       max(3, int(R * 0.07)))
    side, col = port_stbd(helm_deg)
    text(surface, f"helm {abs(helm_deg):4.1f}° {side}", (c[0], rect.bottom - 4), int(R * 0.2),
         col, anchor="midbottom", bold=True)


def port_stbd(deg: float, mid_deg: float = 0.05) -> tuple[str, tuple]:
    """A bridge readout's side word and colour: STBD (green) for +, PORT (red) for -,
    MID (white) within +-``mid_deg``; angles are read out as a magnitude and a side,
    never with a sign."""
    if deg > mid_deg:
        return "STBD", COLORS["stbd"]
    if deg < -mid_deg:
        return "PORT", COLORS["port"]
    return "MID", COLORS["white"]


def draw_rudder_indicator(surface, rect: pygame.Rect, commanded_deg: float, actual_deg: float,
                          max_deg: float = 35.0) -> None:
    """Rudder-angle indicator, all inside ``rect``: arc from 35 port (red) to 35
    starboard (green), needle = actual rudder, cyan triangle = ordered rudder."""
    fs = max(12, int(rect.h * 0.11))
    c = (rect.centerx, rect.bottom - fs * 1.6)
    R = min(rect.w * 0.42, (c[1] - rect.top) * 0.8)
    span = 70.0

    def at(deg, r, centre=c):
        return _polar(centre, r, span * deg / max_deg)   # 0 deg straight up

    def paint(layer, local):
        lc = (c[0] - rect.left, c[1] - rect.top)
        for d in range(-35, 36, 5):
            col = COLORS["port"] if d < 0 else (COLORS["stbd"] if d > 0 else COLORS["white"])
            long = d % 10 == 0 if abs(d) != 35 else True
            pygame.draw.line(layer, col, at(d, R * (0.82 if long else 0.88), lc), at(d, R, lc),
                             3 if long else 2)
            if d % 10 == 0 or abs(d) == 35:
                text(layer, f"{abs(d)}", at(d, R * 0.66, lc), fs, col)
        text(layer, "PORT", (6, 4), fs, COLORS["port"], anchor="topleft", bold=True)
        text(layer, "STBD", (local.right - 6, 4), fs, COLORS["stbd"], anchor="topright", bold=True)

    static_layer(surface, "rudder", rect, paint, max_deg)
    pygame.draw.polygon(surface, COLORS["setpoint"], [at(commanded_deg, R * 1.02),
                                                       at(commanded_deg - 3.0, R * 1.2),
                                                       at(commanded_deg + 3.0, R * 1.2)])
    pygame.draw.line(surface, COLORS["white"], c, at(actual_deg, R * 0.95), max(3, int(R * 0.035)))
    pygame.draw.circle(surface, COLORS["white"], c, max(4, int(R * 0.05)))
    text(surface, f"rudder {abs(actual_deg):4.1f}° {port_stbd(actual_deg)[0]}",
         (rect.centerx - rect.w * 0.02, rect.bottom - 2), fs, COLORS["white"],
         anchor="bottomright")
    text(surface, f"  ordered {abs(commanded_deg):4.1f}° {port_stbd(commanded_deg)[0]}",
         (rect.centerx - rect.w * 0.02, rect.bottom - 2), fs, COLORS["setpoint"],
         anchor="bottomleft")


def draw_rot_indicator(surface, rect: pygame.Rect, rate_degpm: float, range_degpm: float = 60.0) -> None:
    """Rate-of-turn indicator in deg/min on a fixed scale of +-``range_degpm`` (the same
    for every ship of a study): a bar from zero to the present rate, port to the left
    in red, starboard to the right in green, and the digital value."""
    fs = max(12, int(rect.h * 0.14))

    def frame(r):
        return pygame.Rect(r.left + r.w * 0.06, r.top + fs * 1.6, r.w * 0.88, max(8, r.h - fs * 3.4))

    def paint(layer, r):
        pygame.draw.rect(layer, COLORS["panel"], r, border_radius=6)
        inner = frame(r)
        for k in range(-2, 3):
            xx = inner.centerx + inner.w / 2 * k / 2
            pygame.draw.line(layer, COLORS["white"], (xx, inner.bottom), (xx, inner.bottom + 6), 2)
            value = f"{abs(k) * range_degpm / 2:.0f}"
            label, colour = {-2: (f"P {value}", COLORS["port"]),
                             2: (f"{value} S", COLORS["stbd"])}.get(k, (value, COLORS["dim"]))
            text(layer, label, (xx, inner.bottom + 6), fs, colour,
                 anchor={-2: "topleft", 2: "topright"}.get(k, "midtop"))

    static_layer(surface, "rot", rect, paint, range_degpm)
    inner = frame(rect)
    mid = inner.centerx
    half = inner.w / 2
    v = max(-range_degpm, min(range_degpm, rate_degpm))
    x = mid + half * v / range_degpm
    col = COLORS["stbd"] if v > 0 else COLORS["port"]
    bar = pygame.Rect(min(mid, x), inner.top, abs(x - mid), inner.h)
    pygame.draw.rect(surface, col, bar)
    pygame.draw.rect(surface, COLORS["white"], inner, 1)
    side = "STBD" if rate_degpm > 0.5 else ("PORT" if rate_degpm < -0.5 else "")
    over = "  (off scale)" if abs(rate_degpm) > range_degpm else ""
    text(surface, f"RATE OF TURN {abs(rate_degpm):5.1f} °/min {side}{over}",
         (rect.centerx, rect.top + 4), fs, COLORS["white"], anchor="midtop", bold=True)


def _sea_rows(t: float, wave_m: float, period_s: float) -> list[tuple[float, float]]:
    """(depth in [0, 1), brightness) of the wave rows now: crests that come towards the
    ship at the waves' period; more and brighter crests in a higher sea."""
    n = int(min(12, 4 + wave_m * 1.6))
    phase = (t / max(period_s, 1.0)) % 1.0 if wave_m > 0 else 0.0
    return [(((k + phase) / n) ** 1.6, min(1.0, 0.3 + 0.15 * wave_m)) for k in range(n)]


def draw_forward_view(surface, rect: pygame.Rect, heading_deg: float, fov_deg: float = 60.0,
                      t: float = 0.0, course_deg: float | None = None, wave_m: float = 0.0,
                      wave_period_s: float = 6.0) -> None:
    """The view over the bow: sky, a sea whose crests run towards the ship at the
    waves' period (more of them, and foam, in a higher sea), distant landmarks at fixed
    bearings that sweep across as the heading changes, a bow, and a bearing strip with
    the ordered course as a cyan marker."""
    horizon = rect.top + rect.h * 0.55

    def paint(layer, r):
        hz = r.top + r.h * 0.55
        pygame.draw.rect(layer, COLORS["sky"], (r.left, r.top, r.w, hz - r.top))
        pygame.draw.rect(layer, COLORS["sky_top"], (r.left, r.top, r.w, (hz - r.top) * 0.35))
        pygame.draw.rect(layer, COLORS["sea"], (r.left, hz, r.w, r.bottom - hz))

    static_layer(surface, "forward_view", rect, paint)
    px = rect.w / fov_deg
    for row, (depth, bright) in enumerate(_sea_rows(t, wave_m, wave_period_s)):
        y = horizon + (rect.bottom - horizon) * depth
        col = tuple(int(a + (b - a) * bright * depth) for a, b in zip(COLORS["sea_far"], COLORS["foam"]))
        spacing = 10.0 if row % 2 else 7.0
        offset = row * 3.7
        first = math.ceil((heading_deg - fov_deg / 2 - 5 - offset) / spacing)
        last = math.floor((heading_deg + fov_deg / 2 + 5 - offset) / spacing)
        w = px * (0.5 + 2.5 * depth)
        thick = max(1, int(1 + 3 * depth))
        for k in range(first, last + 1):
            x = rect.centerx + (k * spacing + offset - heading_deg) * px
            pygame.draw.line(surface, col, (x - w, y), (x + w, y), thick)
    for bearing, kind, size in LANDMARKS:
        rel = wrap_deg(bearing - heading_deg)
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
            pygame.draw.rect(surface, (90, 90, 100), (x - 0.15 * h, horizon - 1.1 * h, 0.3 * h, 0.3 * h))
            pygame.draw.circle(surface, COLORS["lubber"], (int(x), int(horizon - 1.7 * h)), max(2, int(0.2 * h)))
        else:
            pygame.draw.polygon(surface, (70, 70, 80), [(x - 1.5 * h, horizon - 0.3 * h), (x + 1.5 * h, horizon - 0.3 * h),
                                                        (x + 1.2 * h, horizon), (x - 1.2 * h, horizon)])
            pygame.draw.rect(surface, (90, 90, 100), (x - 0.3 * h, horizon - 0.8 * h, 0.6 * h, 0.5 * h))
    pygame.draw.line(surface, COLORS["white"], (rect.left, horizon), (rect.right, horizon), 1)
    strip = pygame.Rect(rect.left, rect.top, rect.w, max(min_text() * 2, int(rect.h * 0.11)))
    pygame.draw.rect(surface, (20, 30, 45), strip)
    for d in range(0, 360, 5):
        rel = wrap_deg(d - heading_deg)
        if abs(rel) <= fov_deg / 2:
            x = rect.centerx + rel * px
            tall = d % 10 == 0
            pygame.draw.line(surface, COLORS["white"], (x, strip.bottom - (strip.h * (0.35 if tall else 0.18))),
                             (x, strip.bottom), 1)
            if d % 30 == 0:
                text(surface, f"{d:03d}", (x, strip.top + 2), strip.h * 0.5, COLORS["white"],
                     anchor="midtop")
    if course_deg is not None:
        rel = wrap_deg(course_deg - heading_deg)
        x = rect.centerx + max(-fov_deg / 2, min(fov_deg / 2, rel)) * px
        y = strip.bottom
        pygame.draw.polygon(surface, COLORS["setpoint"],
                            [(x, y), (x - strip.h * 0.3, y + strip.h * 0.45),
                             (x + strip.h * 0.3, y + strip.h * 0.45)])
    pygame.draw.line(surface, COLORS["lubber"], (rect.centerx, strip.top), (rect.centerx, strip.bottom), 2)
    bow = [(rect.centerx, horizon + rect.h * 0.12), (rect.centerx - rect.w * 0.18, rect.bottom),
           (rect.centerx + rect.w * 0.18, rect.bottom)]
    pygame.draw.polygon(surface, (45, 45, 50), bow)
    pygame.draw.line(surface, COLORS["lubber"], (rect.centerx, horizon + rect.h * 0.12),
                     (rect.centerx, horizon - rect.h * 0.04), 2)


def draw_alert_panel(surface, panel: pygame.Rect, title: str, line: str, title_size: float,
                     line_size: float) -> None:
    """An alert in a solid panel with an alert-coloured frame (the OpenBridge convention
    for alerts): nothing underneath shows through the text. ``line`` may be empty."""
    pygame.draw.rect(surface, COLORS["panel"], panel, border_radius=10)
    pygame.draw.rect(surface, COLORS["alert"], panel, 3, border_radius=10)
    if line:
        text(surface, title, (panel.centerx, panel.top + panel.height * 0.33), title_size,
             COLORS["alert"], bold=True)
        text(surface, line, (panel.centerx, panel.top + panel.height * 0.72), line_size)
    else:
        text(surface, title, panel.center, title_size, COLORS["alert"], bold=True)


def cue_panel(view: pygame.Rect) -> pygame.Rect:
    """Where a cue over the forward view goes: a solid panel across the sky, under the
    bearing strip, so that it never covers the compass or the rudder indicator."""
    panel = pygame.Rect(0, 0, int(view.w * 0.62), int(max(min_text() * 2.6, view.h * 0.26)))
    panel.midtop = (view.centerx, int(view.top + view.h * 0.17))
    return panel


def draw_banner(surface, rect: pygame.Rect, msg: str, color=None) -> None:
    """A cue (a course change) across the forward view ``rect``: a solid alert panel
    with large bold text, at least 1.8 times the smallest text (it was minimum-size text
    on a shade over the sky, easy to miss without sound)."""
    panel = cue_panel(rect)
    draw_alert_panel(surface, panel, msg, "", max(min_text() * 1.8, panel.h * 0.5), 0)


def draw_status(surface, rect: pygame.Rect, left: str, right: str, alert: str = "") -> None:
    pygame.draw.rect(surface, COLORS["panel"], rect)
    fs = max(12, int(rect.h * 0.6))
    text(surface, left, (rect.left + 10, rect.centery), fs, COLORS["white"], anchor="midleft")
    text(surface, right, (rect.right - 10, rect.centery), fs, COLORS["white"], anchor="midright")
    if alert:
        text(surface, alert, rect.center, fs, COLORS["alert"], bold=True)
