"""A DP trial in progress: the DP plant, a commander (person or automatic DP) and the
crash-safe log, stepped together.

Columns of a DP log (:func:`dp_columns`; units in the names; row k is the state at
t_k and the actuation held over [t_k, t_k+1)):

- ``north_m, east_m, heading_deg``: vessel position and heading (earth);
- ``north_offset_m, east_offset_m, position_offset_m, heading_offset_deg``: the
  position and heading error, as the vessel's offset from the target;
- ``u_mps, v_mps, r_degps``: body velocities;
- ``X_cmd_N, Y_cmd_N, N_cmd_Nm``: tau commanded; ``X_act_N, Y_act_N, N_act_Nm``: tau
  delivered by the thrusters at their actual state; ``feasible``: 1 if the
  allocator met every sector;
- ``gust_mps``: the wind gust u_k; ``current_mps``: the current speed c_k;
- per thruster i = 1..n: ``thr{i}_thrust_cmd_N, thr{i}_azimuth_cmd_deg`` (allocator),
  ``thr{i}_thrust_N, thr{i}_azimuth_deg`` (actual), ``thr{i}_slew_limited`` (1 while its
  azimuth lags the command by more than one step's slew);
- ``input_x, input_y, input_n``: the person's device deflections in [-1, 1] (NaN for
  automatic DP); ``wall_s``, ``event`` as in course keeping;
- ``heading_rad``: the exact heading.

Every SI value is written with ``repr``, so ``X_cmd_N .. N_cmd_Nm``, ``gust_mps`` and
``current_mps`` replay the trial bit for bit (experiments.kinds.dp.replay).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shiphandling.sim.dp.controller import DPController, DPObservation
from shiphandling.sim.dp.plant import Actuation, DPPlant
from shiphandling.sim.units import DEG, wrapped_deg
from shiphandling.specs.dp import DPTrialSpec, allocator_for, dp_current, dp_gust

from ...session import LoggedSession

__all__ = ["DPSession", "DPView", "dp_columns", "dp_commander_for", "THRUSTER_FIELDS"]

THRUSTER_FIELDS = ("thrust_cmd_N", "azimuth_cmd_deg", "thrust_N", "azimuth_deg", "slew_limited")


def dp_columns(n_thrusters: int) -> tuple[str, ...]:
    """The DP log's columns for ``n_thrusters`` thrusters (module docstring)."""
    per = tuple(f"thr{i}_{f}" for i in range(1, n_thrusters + 1) for f in THRUSTER_FIELDS)
    return ("t_s", "north_m", "east_m", "heading_deg", "north_offset_m", "east_offset_m",
            "position_offset_m", "heading_offset_deg", "u_mps", "v_mps", "r_degps",
            "X_cmd_N", "Y_cmd_N", "N_cmd_Nm", "X_act_N", "Y_act_N", "N_act_Nm", "feasible",
            "gust_mps", "current_mps") + per + ("input_x", "input_y", "input_n", "wall_s", "event",
                                 "heading_rad")


def dp_commander_for(spec: DPTrialSpec) -> DPController:
    """The automatic DP controller of a spec (``spec.operator``), reset."""
    return spec.operator.build(spec.vessel, spec.dt)


@dataclass(frozen=True)
class DPView:
    """What the station's DP screen draws at one moment: the observation, the
    thrusters' actual and commanded state, their limits and the forces."""

    observation: DPObservation
    thrust: np.ndarray
    angle: np.ndarray
    thrust_cmd: np.ndarray
    angle_cmd: np.ndarray
    at_slew_limit: np.ndarray
    thrust_limit: np.ndarray
    tau_cmd: tuple
    tau_act: tuple
    time_left_s: float
    wind_mps: float = 0.0
    current_mps: float = 0.0


class DPSession(LoggedSession):
    """One DP trial in progress (experiments.session.LoggedSession).

    ``helm`` has ``command(DPObservation) -> tau`` (N, N, N m) and optionally
    ``raw`` (three device deflections); ``gust`` and ``current`` override the spec's
    series (replay feeds the recorded ones).
    """

    def __init__(self, spec: DPTrialSpec, folder: Path | None, helm, helm_info: dict | None = None,
                 extra_meta: dict | None = None, gust: np.ndarray | None = None,
                 current: np.ndarray | None = None):
        spec.vessel.check_layout(spec.layout)
        self.gust = dp_gust(spec) if gust is None else np.asarray(gust, float)
        self.current = dp_current(spec) if current is None else np.asarray(current, float)
        self.plant = DPPlant(spec.vessel, allocator_for(spec.allocator, spec.layout),
                             spec.weather, spec.dt, spec.eta0)
        self.last: Actuation | None = None
        extra = {"allocator": spec.allocator_label,
                 "gust_rms_mps": float(np.std(self.gust)) if self.gust.size else 0.0,
                 **(extra_meta or {})}
        super().__init__(spec, folder, helm, helm_info, extra, dp_columns(spec.layout.n))

    def observation(self) -> DPObservation:
        g = float(self.gust[self.k]) if self.k < self.gust.size else 0.0
        return self.plant.observation(self.k * self.spec.dt, self.spec.target, g)

    def step(self, wall_s: float = math.nan) -> DPObservation:
        """Read the commander, actuate, log sample k, advance one dt. Returns the
        observation of sample k."""
        obs = self.observation()
        tau = np.asarray(self.helm.command(obs), float)
        act = self.plant.actuate(tau, float(self.gust[self.k]), float(self.current[self.k]))
        self._log(self._row(obs, act, wall_s))
        self.plant.advance(act)
        self.last = act
        self.k += 1
        return obs

    def view(self) -> DPView:
        bank, act, n = self.plant.bank, self.last, self.spec.layout.n
        k = min(self.k, max(self.gust.size - 1, 0))
        zero = (0.0, 0.0, 0.0)
        return DPView(self.observation(), bank.thrust.copy(), bank.angle.copy(),
                      act.thrust_cmd if act else np.zeros(n),
                      act.angle_cmd if act else bank.angle.copy(),
                      bank.at_slew_limit.copy(), np.asarray(bank.thrust_limit, float),
                      tuple(act.tau_cmd) if act else zero, tuple(act.tau_act) if act else zero,
                      self.time_left_s, self.spec.weather.wind_mps + float(self.gust[k]),
                      float(self.current[k]))

    def _row(self, obs: DPObservation, act: Actuation, wall_s: float) -> list:
        off = obs.offset
        raw = getattr(self.helm, "raw", None)
        raw = (math.nan,) * 3 if raw is None else tuple(raw)
        per = []
        for i in range(act.thrust.size):
            per += [act.thrust_cmd[i], wrapped_deg(act.angle_cmd[i]), act.thrust[i],
                    wrapped_deg(act.angle[i]), float(act.at_slew_limit[i])]
        return [obs.t, obs.eta[0], obs.eta[1], wrapped_deg(obs.eta[2]), off[0], off[1],
                math.hypot(off[0], off[1]), off[2] / DEG, obs.nu[0], obs.nu[1], obs.nu[2] / DEG,
                *act.tau_cmd, *act.tau_act, float(act.feasible), float(self.gust[self.k]),
                float(self.current[self.k]),
                *per, *raw, wall_s, "", obs.eta[2]]
