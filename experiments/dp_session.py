"""A DP trial in progress: the DP plant, a commander (person or automatic DP) and the
crash-safe log, stepped together (the DP counterpart of runner.TrialSession).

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
``current_mps`` replay the trial bit for bit (experiments.dp_replay).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sim.dp import Actuation, DPController, DPObservation, DPPlant
from sim.ship import DEG

from .dp_spec import DPTrialSpec, allocator_for, dp_current, dp_gust
from .session_base import LoggedSession
from .trial_log import TrialLogWriter, software_version

__all__ = ["DPSession", "dp_columns", "dp_commander_for", "THRUSTER_FIELDS"]

THRUSTER_FIELDS = ("thrust_cmd_N", "azimuth_cmd_deg", "thrust_N", "azimuth_deg", "slew_limited")


def dp_columns(n_thrusters: int) -> tuple[str, ...]:
    """The DP log's columns for ``n_thrusters`` thrusters (module docstring)."""
    per = tuple(f"thr{i}_{f}" for i in range(1, n_thrusters + 1) for f in THRUSTER_FIELDS)
    return ("t_s", "north_m", "east_m", "heading_deg", "north_offset_m", "east_offset_m",
            "position_offset_m", "heading_offset_deg", "u_mps", "v_mps", "r_degps",
            "X_cmd_N", "Y_cmd_N", "N_cmd_Nm", "X_act_N", "Y_act_N", "N_act_Nm", "feasible",
            "gust_mps", "current_mps") + per + ("input_x", "input_y", "input_n", "wall_s", "event",
                                 "heading_rad")


def _deg_wrapped(rad) -> np.ndarray:
    return np.degrees(np.angle(np.exp(1j * np.asarray(rad, float))))


def dp_commander_for(spec: DPTrialSpec) -> DPController:
    """The automatic DP controller of a spec (``spec.operator``: omega_n, zeta)."""
    params = {k: v for k, v in spec.operator.items() if k != "kind"}
    ctrl = DPController(spec.vessel, spec.dt, **params)
    ctrl.reset()
    return ctrl


class DPSession(LoggedSession):
    """One DP trial in progress (the same interface as runner.TrialSession).

    ``helm`` has ``command(DPObservation) -> tau`` (N, N, N m) and optionally
    ``raw`` (three device deflections); ``gust`` and ``current`` override the spec's
    series (replay feeds the recorded ones).
    """

    def __init__(self, spec: DPTrialSpec, folder: Path, helm, helm_info: dict | None = None,
                 extra_meta: dict | None = None, gust: np.ndarray | None = None,
                 current: np.ndarray | None = None):
        spec.vessel.check_layout(spec.layout)
        self.spec, self.helm = spec, helm
        self.gust = dp_gust(spec) if gust is None else np.asarray(gust, float)
        self.current = dp_current(spec) if current is None else np.asarray(current, float)
        self.plant = DPPlant(spec.vessel, allocator_for(spec.allocator, spec.layout),
                             spec.weather, spec.dt, spec.eta0)
        self.k = 0
        self.last: Actuation | None = None
        meta = {
            "key": spec.key, "kind": "dp", "spec": spec.to_dict(),
            "helm": helm_info if helm_info is not None else getattr(helm, "params", dict)(),
            "software_version": software_version(), "dt": spec.dt,
            "participant": spec.participant, "device": spec.device,
            "allocator": spec.allocator_label,
            "gust_rms_mps": float(np.std(self.gust)) if self.gust.size else 0.0,
            **(extra_meta or {}),
        }
        self.writer = TrialLogWriter(folder, meta, columns=dp_columns(spec.layout.n))

    def observation(self) -> DPObservation:
        g = float(self.gust[self.k]) if self.k < self.gust.size else 0.0
        return self.plant.observation(self.k * self.spec.dt, self.spec.target, g)

    def step(self, wall_s: float = math.nan) -> DPObservation:
        """Read the commander, actuate, log sample k, advance one dt. Returns the
        observation of sample k."""
        obs = self.observation()
        tau = np.asarray(self.helm.command(obs), float)
        act = self.plant.actuate(tau, float(self.gust[self.k]), float(self.current[self.k]))
        self.writer.write_row(self._row(obs, act, wall_s))
        self.plant.advance(act)
        self.last = act
        self.k += 1
        return obs

    def _row(self, obs: DPObservation, act: Actuation, wall_s: float) -> list:
        off = obs.offset
        raw = getattr(self.helm, "raw", None)
        raw = (math.nan,) * 3 if raw is None else tuple(raw)
        per = []
        for i in range(act.thrust.size):
            per += [act.thrust_cmd[i], _deg_wrapped(act.angle_cmd[i]), act.thrust[i],
                    _deg_wrapped(act.angle[i]), float(act.at_slew_limit[i])]
        return [obs.t, obs.eta[0], obs.eta[1], _deg_wrapped(obs.eta[2]), off[0], off[1],
                math.hypot(off[0], off[1]), off[2] / DEG, obs.nu[0], obs.nu[1], obs.nu[2] / DEG,
                *act.tau_cmd, *act.tau_act, float(act.feasible), float(self.gust[self.k]),
                float(self.current[self.k]),
                *per, *raw, wall_s, "", obs.eta[2]]
