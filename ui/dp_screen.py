"""The DP trial screen of the station: plan view of the vessel and its thrusters
around the target, the magnified offset radar with position and heading offsets,
the force bars (tau commanded and delivered) and the thruster table with the
allocator in use. The person commands tau with ui.dp_input; the same station flow
(ui.station) drives it as the course-keeping screen."""

from __future__ import annotations

import math
from collections import deque
from pathlib import Path

from experiments.dp_session import DPSession

from .dp_input import AXES, DPHumanInput, joystick_problem
from .dp_view import (draw_force_bars, draw_offset_radar, draw_plan_view, draw_thruster_table,
                      dp_layout)
from .instruments import COLORS, draw_status, text

__all__ = ["DPScreen"]

TRAIL_S = 120.0        # seconds of track shown
TRAIL_EVERY_S = 0.5


class DPScreen:
    """One DP trial at the station."""

    countdown_hint = "keep the vessel on the target"
    feedback_label = "your rms position offset: {:.2f} m"
    score_name = "rms_position_m"          # what the station's results call the feedback score

    def __init__(self, station, spec):
        self.station, self.spec = station, spec
        device = "joystick" if station.device_index is not None else spec.device
        joy = station._open_joystick() if device == "joystick" else None
        axes = station.dp_axes or AXES
        self.device_note = joystick_problem(joy, axes) if device == "joystick" else None
        if self.device_note:
            station.message = self.device_note
            device, joy = "keyboard", None
        self.helm = DPHumanInput(spec.vessel.tau_max, spec.dt, device, joy, axes=axes)
        self.trail = deque(maxlen=int(TRAIL_S / TRAIL_EVERY_S))
        self._last_trail_t = -math.inf
        self.hull = spec.vessel.hull_outline()
        self.half_width_m = 0.8 * spec.vessel.length_m

    def open_session(self, folder: Path) -> DPSession:
        info = self.helm.params()
        if self.device_note:
            info.update(requested_device="joystick", device_note=self.device_note)
        session = DPSession(self.spec, folder, self.helm, helm_info=info,
                            extra_meta={"interface": "pygame DP station"}).open()
        if self.device_note:
            session.event("keyboard_fallback")
        return session

    def handle_event(self, ev, size) -> str | None:
        return self.helm.handle_event(ev)

    @staticmethod
    def error_sample(obs) -> float:
        """The feedback score's sample: distance of midships from the target (m)."""
        return math.hypot(obs.offset[0], obs.offset[1])

    def draw(self, surface, session, paused: bool, participant: str) -> None:
        r = dp_layout(surface.get_size())
        spec = session.spec
        obs = session.observation()
        act = session.last
        bank = session.plant.bank
        if obs.t - self._last_trail_t >= TRAIL_EVERY_S:
            self.trail.append((float(obs.eta[0]), float(obs.eta[1])))
            self._last_trail_t = obs.t
        n = spec.layout.n
        thrust_cmd = act.thrust_cmd if act else [0.0] * n
        angle_cmd = act.angle_cmd if act else bank.angle
        draw_plan_view(surface, r["plan"], self.hull, spec.layout.thrusters, obs.eta, obs.target,
                       bank.thrust, bank.angle, thrust_cmd, angle_cmd, bank.at_slew_limit,
                       bank.thrust_limit, self.trail, self.half_width_m)
        off = obs.offset
        draw_offset_radar(surface, r["radar"], off, math.degrees(off[2]),
                          [(a - obs.target[0], b - obs.target[1]) for a, b in self.trail])
        tau_cmd = act.tau_cmd if act else (0.0, 0.0, 0.0)
        tau_act = act.tau_act if act else (0.0, 0.0, 0.0)
        draw_force_bars(surface, r["bars"], tau_cmd, tau_act, spec.vessel.tau_max)
        draw_thruster_table(surface, r["thrusters"], [t.name for t in spec.layout.thrusters],
                            bank.thrust, bank.angle, thrust_cmd, angle_cmd, bank.at_slew_limit,
                            bank.thrust_limit, spec.allocator_label)
        left = f"{spec.trial}{' (practice)' if spec.practice else ''} - {participant}"
        mins, secs = divmod(int(session.time_left_s), 60)
        right = f"input: {self.helm.device}   time left {mins}:{secs:02d}"
        draw_status(surface, r["status"], left, right, "PAUSED" if paused else "")
        if self.device_note:
            plan = r["plan"]
            text(surface, self.device_note, (plan.centerx, plan.top + 8),
                 max(12, int(plan.h * 0.026)), COLORS["lubber"], anchor="midtop", bold=True)
