"""A course-keeping trial in progress: the simulation core (AII.1)-(AII.2), the
yaw-rate disturbance (4.19), a helm (person or model) and the crash-safe log, stepped
together.

Columns (:data:`COLUMNS`, units in the names): row k is the state at t_k = k dt and
the inputs held over [t_k, t_k+1), the helm command and the disturbance.
``*_rad`` / ``*_radps`` columns hold the exact SI values the simulation used and are
what replay feeds back; the degree columns are for people. ``yaw_rate_degps`` is the
rate a rate-of-turn indicator shows (ship rate plus the output disturbance);
``heading_error_deg`` is ordered course minus heading (Fig. 2.7); ``device_raw`` is the
helm device's raw value (key direction, joystick axis, mouse wheel angle).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shiphandling.sim.controllers import Observation
from shiphandling.sim.core import Simulation
from shiphandling.sim.units import DEG, wrap_angle
from shiphandling.specs.course import TrialSpec, trial_disturbance

from ...session import LoggedSession

__all__ = ["COLUMNS", "CourseSession", "CourseView", "course_row"]

COLUMNS = (
    "t_s", "heading_deg", "course_deg", "heading_error_deg", "yaw_rate_degps",
    "helm_cmd_deg", "rudder_deg", "disturbance_degps", "device_raw", "wall_s", "event",
    "heading_rad", "helm_cmd_rad", "disturbance_radps",
)
_D = 180.0 / math.pi


def course_row(t, heading, course, rate, helm_cmd, rudder, disturbance, device_raw=math.nan,
               wall_s=math.nan) -> tuple:
    """One row of :data:`COLUMNS` from SI values (rad, rad/s, s); degrees derived here."""
    return (t, heading * _D, course * _D, wrap_angle(course - heading) * _D, rate * _D,
            helm_cmd * _D, rudder * _D, disturbance * _D, device_raw, wall_s, "", heading,
            helm_cmd, disturbance)


@dataclass(frozen=True)
class CourseView:
    """What the station's course-keeping screen draws at one moment."""

    observation: Observation
    rudder_cmd: float          # rad, after the rudder limit
    time_left_s: float


class CourseSession(LoggedSession):
    """One course-keeping trial in progress (experiments.session.LoggedSession).

    ``helm`` has ``command(Observation) -> delta*`` (rad) and optionally ``raw``;
    ``disturbance`` replaces the spec's yaw-rate series (rad/s per step).
    """

    def __init__(self, spec: TrialSpec, folder: Path | None, helm, helm_info: dict | None = None,
                 extra_meta: dict | None = None, disturbance: np.ndarray | None = None):
        if disturbance is None:
            self.disturbance, self.multisine = trial_disturbance(spec)
        else:
            self.disturbance, self.multisine = np.asarray(disturbance, float), None
        self.sim = Simulation(spec.ship, spec.dt, psi0=spec.course_at(0.0))
        extra = {"multisine": self.multisine.to_dict() if self.multisine else None,
                 "disturbance_rms_degps": float(np.std(self.disturbance)) / DEG,
                 **(extra_meta or {})}
        super().__init__(spec, folder, helm, helm_info, extra, COLUMNS)

    def observation(self) -> Observation:
        s = self.sim.state
        i = self.disturbance[self.k] if self.k < self.disturbance.size else 0.0
        return Observation(self.k * self.spec.dt, s.psi, self.spec.course_at(s.t),
                           s.r + i, s.delta)

    def step(self, wall_s: float = math.nan) -> Observation:
        """Read the helm, log sample k, advance the core one dt. Returns the
        observation of sample k (what the helm saw and the log holds)."""
        obs = self.observation()
        cmd = float(self.helm.command(obs))
        i = float(self.disturbance[self.k])
        self._log(course_row(obs.t, obs.heading, obs.course, obs.rate, cmd, obs.rudder, i,
                             getattr(self.helm, "raw", math.nan), wall_s))
        self.k += 1
        self.sim.step(cmd, i)
        return obs

    def view(self) -> CourseView:
        return CourseView(self.observation(), self.sim.state.delta_cmd, self.time_left_s)
