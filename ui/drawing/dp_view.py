"""DP station instruments drawn with pygame at any size: the plan view (vessel to
scale, thrusters, the target with its heading, wind and current arrows, the velocity
readout), the offset radar, the force bars and the thruster table.

Plan view conventions: north up, east right, earth-fixed and centred on the target.
A thruster's arrow points along its force direction delta_i (Ioki & Kajiwara (1):
0 = force ahead) with a length proportional to its thrust: filled = actual, thin
white line = the allocator's command; orange while the thruster is at its slew
limit. A thruster's sector (centre +- theta_max) is the faint wedge behind it.
Angles come in radians (state) and are shown in degrees.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pygame

from shiphandling.sim.units import wrap_deg

if TYPE_CHECKING:
    from shiphandling.experiments.kinds.dp.session import DPView

from .instruments import COLORS, static_layer, text

__all__ = ["draw_plan_view", "draw_offset_radar", "draw_force_bars", "draw_thruster_table",
           "draw_environment", "dp_layout", "DP_COLORS"]

DP_COLORS = {"sea": (22, 48, 72), "grid": (40, 70, 98), "hull": (196, 200, 206),
             "deck": (150, 156, 166), "actual": (60, 200, 110), "slew": (250, 150, 40),
             "sector": (50, 84, 112), "target": COLORS["setpoint"], "trail": (120, 170, 215),
             "wind": (235, 235, 240), "current": (90, 190, 255)}


def dp_layout(size) -> dict[str, pygame.Rect]:
    """Rects of the DP trial screen for a window of ``size``."""
    w, h = size
    status_h = max(24, int(h * 0.045))
    body = h - status_h
    plan_w = min(int(w * 0.6), body)
    right = pygame.Rect(plan_w, 0, w - plan_w, body)
    radar_h = int(body * 0.42)
    bars_h = int(body * 0.26)
    return {"plan": pygame.Rect(0, 0, plan_w, body),
            "radar": pygame.Rect(right.left, 0, right.w, radar_h),
            "bars": pygame.Rect(right.left, radar_h, right.w, bars_h),
            "thrusters": pygame.Rect(right.left, radar_h + bars_h, right.w, body - radar_h - bars_h),
            "status": pygame.Rect(0, h - status_h, w, status_h)}


_WEDGE = tuple(-1.0 + 2.0 * k / 11 for k in range(12))
"""Fractions of a sector's half-width at which its wedge is drawn (12 points)."""


def _screen_dir(angle: float) -> tuple[float, float]:
    """Screen vector of an earth direction (rad clockwise from north)."""
    return math.sin(angle), -math.cos(angle)


def draw_plan_view(surface, rect: pygame.Rect, hull: np.ndarray, thrusters, eta, target,
                   view: DPView, trail=(), half_width_m: float = 45.0) -> None:
    """The vessel (``hull`` polygon, body m) at ``eta`` = (north, east, psi) around the
    ``target``; ``thrusters`` are sim.dp.thrusters.Thruster (positions, sectors), drawn
    with what they do now (the session's ``view``: thrusts, angles, slew limits)."""
    thrust, angle, thrust_cmd, angle_cmd = view.thrust, view.angle, view.thrust_cmd, view.angle_cmd
    at_slew_limit, thrust_limit = view.at_slew_limit, view.thrust_limit
    s = min(rect.w, rect.h) / (2 * half_width_m)
    cx, cy = rect.center
    fs = max(11, int(rect.h * 0.022))

    def pt(north, east):
        return (cx + (east - target[1]) * s, cy - (north - target[0]) * s)

    def paint(layer, r):        # sea, 10 m grid, north arrow and scale bar: static
        layer.fill(DP_COLORS["sea"])
        lx, ly = r.center
        step = 10.0
        for k in range(-int(half_width_m // step) - 1, int(half_width_m // step) + 2):
            x, y = lx + k * step * s, ly - k * step * s
            pygame.draw.line(layer, DP_COLORS["grid"], (x, r.top), (x, r.bottom), 1)
            pygame.draw.line(layer, DP_COLORS["grid"], (r.left, y), (r.right, y), 1)
        nx0, ny0 = r.left + r.w * 0.06, r.top + r.h * 0.1
        pygame.draw.polygon(layer, COLORS["white"], [(nx0, ny0 - fs * 1.6), (nx0 - fs * 0.5, ny0),
                                                     (nx0 + fs * 0.5, ny0)])
        text(layer, "N", (nx0, ny0 + 2), fs, COLORS["white"], anchor="midtop", bold=True)
        y = r.bottom - fs * 1.6
        x0 = r.left + r.w * 0.05
        pygame.draw.line(layer, COLORS["white"], (x0, y), (x0 + 10.0 * s, y), 3)
        text(layer, "10 m", (x0 + 5.0 * s, y - 4), fs, COLORS["white"], anchor="midbottom")

    static_layer(surface, "plan", rect, paint, half_width_m)
    tx, ty = pt(target[0], target[1])
    # hull
    n0, e0, psi = eta
    c, sn = math.cos(psi), math.sin(psi)

    def body(x, y):
        return pt(n0 + c * x - sn * y, e0 + sn * x + c * y)

    pygame.draw.polygon(surface, DP_COLORS["hull"], [body(x, y) for x, y in hull])
    pygame.draw.polygon(surface, (90, 96, 104), [body(x, y) for x, y in hull], 2)
    bow = max(p[0] for p in hull)
    pygame.draw.line(surface, DP_COLORS["deck"], body(-bow, 0), body(bow * 0.9, 0), 1)
    pygame.draw.circle(surface, (40, 40, 40), [int(v) for v in body(0, 0)], max(3, int(s * 0.6)))
    # trail of midships and the target, on top of the hull
    if len(trail) > 1:
        pygame.draw.lines(surface, DP_COLORS["trail"], False, [pt(n, e) for n, e in trail], 2)
    arm = max(8, int(s * 2.5))
    for width, col in ((7, (20, 20, 20)), (3, DP_COLORS["target"])):
        pygame.draw.line(surface, col, (tx - arm, ty), (tx + arm, ty), width)
        pygame.draw.line(surface, col, (tx, ty - arm), (tx, ty + arm), width)
    # target heading: a cyan arrow from the target; own heading: a yellow line ahead
    dx, dy = _screen_dir(target[2])
    reach = half_width_m * 0.8 * s
    tip = (tx + dx * reach, ty + dy * reach)
    for width, col in ((7, (20, 20, 20)), (3, DP_COLORS["target"])):
        pygame.draw.line(surface, col, (tx, ty), tip, width)
    nx, ny = -dy, dx
    head = max(10, int(s * 3))
    pygame.draw.polygon(surface, DP_COLORS["target"],
                        [(tip[0] + dx * head, tip[1] + dy * head),
                         (tip[0] + nx * head * 0.6, tip[1] + ny * head * 0.6),
                         (tip[0] - nx * head * 0.6, tip[1] - ny * head * 0.6)])
    text(surface, "target heading", (tip[0] + dx * head * 1.3 + fs * 0.4, tip[1] + dy * head * 1.3),
         fs, DP_COLORS["target"], anchor="midleft", bold=True)
    pygame.draw.line(surface, COLORS["lubber"], body(bow, 0), body(bow * 1.7, 0), 3)
    # thrusters
    L = 2 * bow
    for i, t in enumerate(thrusters):
        p = body(t.x, t.y)
        if t.theta_max < math.pi / 2 - 1e-9:
            reach = L * 0.09 * s
            wedge = [p] + [(p[0] + math.sin(a) * reach, p[1] - math.cos(a) * reach)
                           for a in (psi + t.center + t.theta_max * f for f in _WEDGE)]
            pygame.draw.polygon(surface, DP_COLORS["sector"], wedge)
        frac = min(1.0, thrust[i] / thrust_limit[i])
        frac_cmd = min(1.0, thrust_cmd[i] / thrust_limit[i])
        col = DP_COLORS["slew"] if at_slew_limit[i] else DP_COLORS["actual"]
        d = _screen_dir(psi + angle[i])
        length = L * 0.3 * s * frac
        tip = (p[0] + d[0] * length, p[1] + d[1] * length)
        width = max(3, int(s * 1.2))
        pygame.draw.line(surface, col, p, tip, width)
        if length > 6:
            nx, ny = -d[1], d[0]
            head = max(6, int(s * 2.0))
            pygame.draw.polygon(surface, col, [(tip[0] + d[0] * head, tip[1] + d[1] * head),
                                               (tip[0] + nx * head * 0.7, tip[1] + ny * head * 0.7),
                                               (tip[0] - nx * head * 0.7, tip[1] - ny * head * 0.7)])
        dc = _screen_dir(psi + angle_cmd[i])
        lc = L * 0.3 * s * frac_cmd
        pygame.draw.line(surface, COLORS["white"], p, (p[0] + dc[0] * lc, p[1] + dc[1] * lc), 1)
        pygame.draw.circle(surface, (30, 30, 30), [int(v) for v in p], max(4, int(s * 1.3)))
        pygame.draw.circle(surface, col, [int(v) for v in p], max(4, int(s * 1.3)), 2)


def _arrow(surface, start, direction, length, color, width=4) -> None:
    dx, dy = direction
    tip = (start[0] + dx * length, start[1] + dy * length)
    pygame.draw.line(surface, color, start, tip, width)
    nx, ny = -dy, dx
    head = max(8, length * 0.3)
    pygame.draw.polygon(surface, color, [(tip[0] + dx * head * 0.6, tip[1] + dy * head * 0.6),
                                         (tip[0] + nx * head * 0.4, tip[1] + ny * head * 0.4),
                                         (tip[0] - nx * head * 0.4, tip[1] - ny * head * 0.4)])


def draw_environment(surface, rect: pygame.Rect, wind_mps: float, wind_from_deg: float,
                     current_mps: float, current_to_deg: float, nu, heading: float) -> None:
    """Wind (arrow blowing from its direction) and current (arrow setting towards its
    direction) in the plan view's bottom right corner, and the vessel's velocity: speed,
    surge, sway and rate of turn."""
    fs = max(12, int(rect.h * 0.022))
    box = pygame.Rect(0, 0, int(max(rect.w * 0.36, fs * 17)), int(fs * 10.5))
    box.bottomright = (rect.right - 8, rect.bottom - 8)
    pygame.draw.rect(surface, (12, 28, 44), box, border_radius=6)
    r = fs * 1.4
    for k, (label, speed, towards, col) in enumerate((
            ("WIND", wind_mps, math.radians(wind_from_deg) + math.pi, DP_COLORS["wind"]),
            ("CURRENT", current_mps, math.radians(current_to_deg), DP_COLORS["current"]))):
        c = (box.left + r + 10, box.top + fs * 1.6 + k * fs * 3.0)
        if speed > 0.05:
            d = _screen_dir(towards)
            _arrow(surface, (c[0] - d[0] * r * 0.7, c[1] - d[1] * r * 0.7), d, r * 1.2, col, 3)
        word = "from" if label == "WIND" else "to"
        deg = wind_from_deg if label == "WIND" else current_to_deg
        what = f"{speed:.1f} m/s {word} {deg % 360:03.0f}°" if speed > 0.05 else "none"
        text(surface, f"{label} {what}", (c[0] + r * 1.3, c[1]), fs, col, anchor="midleft",
             bold=True)
    u, v, rr = nu
    text(surface, f"SPEED {math.hypot(u, v):.2f} m/s", (box.left + 10, box.bottom - fs * 3.3), fs,
         COLORS["white"], anchor="midleft", bold=True)
    text(surface, f"surge {u:+.2f}  sway {v:+.2f} m/s", (box.left + 10, box.bottom - fs * 1.9),
         fs, COLORS["dim"], anchor="midleft")
    text(surface, f"turning {math.degrees(rr) * 60:+.1f}°/min", (box.left + 10,
         box.bottom - fs * 0.7), fs, COLORS["dim"], anchor="midleft")


def draw_offset_radar(surface, rect: pygame.Rect, offset, heading_offset_deg: float,
                      trail_offsets=()) -> None:
    """The offset of midships from the target, magnified: rings, a dot, a trail and
    the readouts of position and heading offset."""
    fs = max(12, int(rect.h * 0.06))
    R = min(rect.w * 0.46, rect.h * 0.78) / 2
    dist = math.hypot(offset[0], offset[1])
    recent = max([dist] + [math.hypot(n, e) for n, e in trail_offsets])
    rng = next((r for r in (2.0, 5.0, 10.0, 20.0, 50.0) if r >= recent * 1.1), 100.0)

    def centre(r):
        return (r.left + r.w * 0.04 + R + fs, r.top + r.h * 0.1 + R)

    def paint(layer, r):        # panel, rings, axes and their labels: static per range
        layer.fill(COLORS["panel"])
        c = centre(r)
        for k in (1, 2):
            pygame.draw.circle(layer, COLORS["dim"], [int(v) for v in c], int(R * k / 2), 1)
        pygame.draw.line(layer, COLORS["dim"], (c[0] - R, c[1]), (c[0] + R, c[1]), 1)
        pygame.draw.line(layer, COLORS["dim"], (c[0], c[1] - R), (c[0], c[1] + R), 1)
        text(layer, f"{rng / 2:g} m", (c[0] + R * 0.5 * 0.72, c[1] - R * 0.5 * 0.72), fs - 2,
             COLORS["dim"], anchor="bottomleft")
        text(layer, f"{rng:g} m", (c[0] + R * 0.72, c[1] - R * 0.72), fs - 2, COLORS["dim"],
             anchor="bottomleft")
        text(layer, "N", (c[0], c[1] - R - 2), fs - 2, COLORS["dim"], anchor="midbottom")
        x = c[0] + R + fs * 1.5
        text(layer, "POSITION OFFSET", (x, r.top + r.h * 0.12), fs, COLORS["dim"],
             anchor="topleft")
        text(layer, "HEADING OFFSET", (x, r.top + r.h * 0.52), fs, COLORS["dim"],
             anchor="topleft")

    static_layer(surface, "radar", rect, paint, rng)
    c = centre(rect)
    k = R / rng
    if len(trail_offsets) > 1:
        pts = [(c[0] + max(-rng, min(rng, e)) * k, c[1] - max(-rng, min(rng, n)) * k)
               for n, e in trail_offsets]
        pygame.draw.lines(surface, DP_COLORS["trail"], False, pts, 2)
    dot = (c[0] + max(-rng, min(rng, offset[1])) * k, c[1] - max(-rng, min(rng, offset[0])) * k)
    pygame.draw.circle(surface, COLORS["lubber"], [int(v) for v in dot], max(5, int(R * 0.05)))
    x = c[0] + R + fs * 1.5
    col = COLORS["stbd"] if dist < 1.0 else (COLORS["lubber"] if dist < 3.0 else COLORS["port"])
    text(surface, f"{dist:5.2f} m", (x, rect.top + rect.h * 0.2), int(fs * 1.8), col,
         anchor="topleft", bold=True)
    text(surface, f"N {offset[0]:+6.2f}  E {offset[1]:+6.2f}", (x, rect.top + rect.h * 0.36), fs,
         COLORS["white"], anchor="topleft")
    hcol = COLORS["stbd"] if abs(heading_offset_deg) < 1 else (
        COLORS["lubber"] if abs(heading_offset_deg) < 3 else COLORS["port"])
    text(surface, f"{heading_offset_deg:+5.1f}°", (x, rect.top + rect.h * 0.6), int(fs * 1.8), hcol,
         anchor="topleft", bold=True)


def draw_force_bars(surface, rect: pygame.Rect, tau_cmd, tau_act, tau_max, labels=None) -> None:
    """Commanded (hollow marker) and delivered (bar) X, Y, N as fractions of tau_max."""
    labels = labels or ("surge X", "sway Y", "yaw N")
    fs = max(12, int(rect.h * 0.1))

    def rows(r):
        top = r.top + fs * 2
        row_h = (r.bottom - top - 6) / 3
        left, width = r.left + r.w * 0.22, r.w * 0.56
        return [(top + k * row_h + row_h * 0.2, row_h * 0.5) for k in range(3)], left, width

    def paint(layer, r):
        layer.fill(COLORS["panel"])
        text(layer, "FORCE: delivered (bar), commanded (marker)", (r.left + 12, r.top + 6), fs,
             COLORS["dim"], anchor="topleft")
        spans, left, width = rows(r)
        for k, (y, hgt) in enumerate(spans):
            text(layer, labels[k], (r.left + 12, y + hgt / 2), fs, COLORS["white"], anchor="midleft")
            pygame.draw.rect(layer, COLORS["bg"], (left, y, width, hgt))

    static_layer(surface, "force_bars", rect, paint, tuple(labels))
    spans, left, width = rows(rect)
    mid = left + width / 2
    units = ("kN", "kN", "kN m")
    for k, (y, hgt) in enumerate(spans):
        a = max(-1.0, min(1.0, tau_act[k] / tau_max[k]))
        x = mid + a * width / 2
        pygame.draw.rect(surface, DP_COLORS["actual"], (min(mid, x), y, abs(x - mid), hgt))
        cm = mid + max(-1.0, min(1.0, tau_cmd[k] / tau_max[k])) * width / 2
        pygame.draw.rect(surface, COLORS["white"], (cm - 3, y - 3, 6, hgt + 6), 2)
        pygame.draw.line(surface, COLORS["dim"], (mid, y - 2), (mid, y + hgt + 2), 1)
        text(surface, f"{tau_act[k] / 1e3:+7.0f} {units[k]}", (left + width + 10, y + hgt / 2),
             fs, COLORS["white"], anchor="midleft")


def draw_thruster_table(surface, rect: pygame.Rect, names, view: DPView,
                        allocator_label: str) -> None:
    """One row per thruster of the session's ``view``: thrust (% of its maximum), azimuth
    actual and commanded, slew flag."""
    thrust, angle, angle_cmd = view.thrust, view.angle, view.angle_cmd
    at_slew_limit, thrust_limit = view.at_slew_limit, view.thrust_limit
    fs = max(12, int(rect.h * 0.075))
    cols = (0.03, 0.36, 0.56, 0.8)

    def paint(layer, r):
        layer.fill(COLORS["panel"])
        title = "THRUSTERS" + (f" - allocator: {allocator_label}" if allocator_label else "")
        text(layer, title, (r.left + 12, r.top + 6), fs, COLORS["white"], anchor="topleft",
             bold=True)
        for x, h in zip(cols, ("", "thrust %", "azimuth °", "ordered °")):
            text(layer, h, (r.left + r.w * x, r.top + fs * 2.2), fs, COLORS["dim"], anchor="topleft")

    static_layer(surface, "thrusters", rect, paint, allocator_label)
    y = rect.top + fs * 2.2
    row = fs * 1.5
    for i, name in enumerate(names):
        yy = y + row * (i + 1)
        slew = bool(at_slew_limit[i])
        col = DP_COLORS["slew"] if slew else COLORS["white"]
        deg = lambda a: wrap_deg(math.degrees(a))  # noqa: E731
        cells = (name + ("  SLEW" if slew else ""), f"{100 * thrust[i] / thrust_limit[i]:5.1f}",
                 f"{deg(angle[i]):+6.1f}", f"{deg(angle_cmd[i]):+6.1f}")
        for x, cell in zip(cols, cells):
            text(surface, cell, (rect.left + rect.w * x, yy), fs, col, anchor="topleft")
