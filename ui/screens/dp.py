"""The DP trial screen of the station: plan view of the vessel and its thrusters
around the target (with the target heading, wind and current arrows and a velocity
readout), the magnified offset radar with position and heading offsets, the force bars
(tau commanded and delivered) and the thruster table. With ``blind = true`` in the
trial (the default) the allocator is not named anywhere on screen; it is still logged.
The person commands tau with ui.input.dp; it draws the session's view
(experiments.kinds.dp.session)."""

from __future__ import annotations

import math
from collections import deque

import pygame

from ..drawing.dp_view import (
    dp_layout,
    draw_environment,
    draw_force_bars,
    draw_offset_radar,
    draw_plan_view,
    draw_thruster_table,
)
from ..input.devices import choose_device
from ..input.dp import AXES, DPHumanInput, axes_needed
from .base import TrialScreen

__all__ = ["DPScreen"]

TRAIL_S = 120.0        # seconds of track shown
TRAIL_EVERY_S = 0.5


class DPScreen(TrialScreen):
    """One DP trial at the station."""

    interface = "pygame DP station"
    covers_screen = True
    countdown_hint = "keep the vessel on the target"
    score_format = "{:.2f} m"
    feedback_label = "your average distance from the target: {:.2f} m"
    result_label = "rms position offset {:.2f} m"
    screenshot_keys = ((pygame.K_w, 0.6, 0.0), (pygame.K_d, 0.4, 0.0), (pygame.K_e, 0.3, 14.0))
    """(key, seconds held, seconds after) the screenshots press before the trial shot."""

    def __init__(self, context, spec):
        axes = context.dp_axes or AXES
        super().__init__(context, spec, choose_device(
            spec.device, context.device_index, axes_needed(axes),
            "DP", "commanding", context.open_joystick, " (X, Y and a twist for N)"))
        self.helm = DPHumanInput(spec.vessel.tau_max, spec.dt, self.choice.device,
                                 self.choice.joystick, axes=axes)
        self.trail = deque(maxlen=int(TRAIL_S / TRAIL_EVERY_S))
        self._last_trail_t = -math.inf
        self.hull = spec.vessel.hull_outline()
        self.half_width_m = 0.8 * spec.vessel.length_m

    def handle_event(self, ev, size) -> None:
        self.helm.handle_event(ev)

    def draw(self, surface, view, paused: bool, label: str) -> None:
        r = dp_layout(surface.get_size())          # the rects tile the whole window
        spec = self.spec
        obs = view.observation
        if obs.t - self._last_trail_t >= TRAIL_EVERY_S:
            self.trail.append((float(obs.eta[0]), float(obs.eta[1])))
            self._last_trail_t = obs.t
        draw_plan_view(surface, r["plan"], self.hull, spec.layout.thrusters, obs.eta, obs.target,
                       view, self.trail, self.half_width_m)
        w = spec.weather
        draw_environment(surface, r["plan"], view.wind_mps, w.wind_from_deg, view.current_mps,
                         w.current_to_deg, obs.nu, obs.eta[2])
        off = obs.offset
        draw_offset_radar(surface, r["radar"], off, math.degrees(off[2]),
                          [(a - obs.target[0], b - obs.target[1]) for a, b in self.trail])
        draw_force_bars(surface, r["bars"], view.tau_cmd, view.tau_act, spec.vessel.tau_max)
        draw_thruster_table(surface, r["thrusters"], [t.name for t in spec.layout.thrusters],
                            view, "" if spec.blind else spec.allocator_label)
        self.draw_status(surface, r["status"], view.time_left_s, paused, label, "input")
        self.draw_device_note(surface, r["plan"], obs.t, top=True)
