"""Dynamic positioning: the plant a DP trial steps (vessel, rate-limited thrusters,
allocator, weather) and a headless closed-loop run with the automatic controller.

One step of :class:`DPPlant` at t_k (what a DP trial logs as row k):

1. a commander (the automatic controller, or a person at the station) gives the
   force command tau_cmd = (X, Y, N) in body axes (N, N, N m);
2. the allocator turns tau_cmd / force_unit into the extended thrust vector T_ex
   ((2), (11)); its thrusts times force_unit and its angles are the thruster
   commands;
3. the thrusters follow the commands at most at their slew and thrust rates
   (sim.dp.vessel.ThrusterBank: this is how the rate-limited thrusters follow the
   allocator's jumps; a thruster whose actual azimuth lags its command by more
   than one step's slew is *at the slew limit*);
4. the force delivered at the actual thruster state, tau_act ((26)-(28)), and the
   wind force (mean + gust u_k) and the current (speed c_k) act on the vessel over
   [t_k, t_k+1).

The automatic station-keeping controller is sim.dp.controller.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core import DEFAULT_DT
from ..units import wrap_angles
from .controller import DPController, DPObservation
from .vessel import (
    Environment,
    ThrusterBank,
    Vessel,
    VesselParams,
    current_series,
    wind_gust_series,
)

__all__ = ["DPPlant", "Actuation", "DPRun", "run_dp"]


@dataclass(frozen=True)
class Actuation:
    """One step's actuation: command, allocation (allocator units), thruster
    commands (N, rad) and actual state, delivered force, wind force (earth, N) and
    current velocity (earth, m/s)."""

    tau_cmd: np.ndarray
    T_ex: np.ndarray
    feasible: bool
    thrust_cmd: np.ndarray
    angle_cmd: np.ndarray
    thrust: np.ndarray
    angle: np.ndarray
    at_slew_limit: np.ndarray
    tau_act: np.ndarray
    wind: np.ndarray
    current: np.ndarray


class DPPlant:
    """Vessel + thrusters + allocator + weather (module docstring, steps 2-4).

    ``actuate(tau_cmd, gust_mps, current_mps)`` runs steps 2-3 and returns the
    :class:`Actuation`;
    ``advance(actuation)`` integrates the vessel over one dt with it.
    """

    def __init__(self, params: VesselParams, allocator, env: Environment, dt: float,
                 eta0=(0.0, 0.0, 0.0)):
        self.params, self.allocator, self.env, self.dt = params, allocator, env, dt
        self.vessel = Vessel(params, eta0)
        self.bank = ThrusterBank(allocator.layout, thrust_max=params.thrust_max_N)
        self.unit = params.force_unit_N

    def observation(self, t: float, target, gust_mps: float) -> DPObservation:
        return DPObservation(t, self.vessel.eta.copy(), self.vessel.nu.copy(),
                             np.asarray(target, float), self.env.wind_force_earth(gust_mps))

    def actuate(self, tau_cmd, gust_mps: float, current_mps: float | None = None) -> Actuation:
        tau_cmd = np.asarray(tau_cmd, float)
        a = self.allocator.allocate(tau_cmd / self.unit)
        thrust_cmd, angle_cmd = a.thrust * self.unit, np.radians(a.angle_deg)
        self.bank.follow(thrust_cmd, angle_cmd, self.dt)
        return Actuation(tau_cmd, a.T_ex, bool(a.feasible), thrust_cmd, angle_cmd,
                         self.bank.thrust.copy(), self.bank.angle.copy(),
                         self.bank.at_slew_limit.copy(), self.bank.force(),
                         self.env.wind_force_earth(gust_mps), self.env.current_earth(current_mps))

    def advance(self, act: Actuation) -> None:
        self.vessel.step(act.tau_act, self.dt, act.wind, act.current)


@dataclass(frozen=True)
class DPRun:
    t: np.ndarray
    eta: np.ndarray          # (n, 3)
    tau_cmd: np.ndarray      # (n, 3) N, N m
    tau_act: np.ndarray
    T_ex: np.ndarray         # (n, 2 n_thr), allocator units
    thrust: np.ndarray       # actual (n, n_thr), N
    angle: np.ndarray        # actual (n, n_thr), rad
    at_slew_limit: np.ndarray
    dt: float

    def position_error(self, target) -> np.ndarray:
        return np.hypot(self.eta[:, 0] - target[0], self.eta[:, 1] - target[1])

    def heading_error_deg(self, target) -> np.ndarray:
        return np.degrees(wrap_angles(self.eta[:, 2] - target[2]))

    def thrust_cost(self) -> float:
        """The cost J = integral ||T_ex|| dt (25) (allocator units x s)."""
        return float(np.sum(np.linalg.norm(self.T_ex, axis=1)) * self.dt)

    def time_at_slew_limit_s(self) -> float:
        return float(np.sum(self.at_slew_limit) * self.dt / self.at_slew_limit.shape[1])


def run_dp(allocator, env: Environment, duration_s: float = 600.0, dt: float = DEFAULT_DT,
           seed: int = 0, target=(0.0, 0.0, 0.0), eta0=(0.0, 0.0, 0.0),
           params: VesselParams = VesselParams()) -> DPRun:
    """Closed-loop automatic DP with ``allocator`` (positions of its layout in m) at the
    DP trial spec's default step (sim.core.DEFAULT_DT), without a log (the trial runner
    logs the same loop: experiments.kinds.dp.session)."""
    n = int(round(duration_s / dt))
    plant = DPPlant(params, allocator, env, dt, eta0)
    ctrl = DPController(params, dt)
    gust = wind_gust_series(env, duration_s, dt, np.random.default_rng(seed))
    current = current_series(env, duration_s, dt, np.random.default_rng([seed, 1]))
    k_out = allocator.layout.n
    out = {k: np.empty((n, 3)) for k in ("eta", "tau_cmd", "tau_act")}
    T_ex = np.empty((n, 2 * k_out))
    thrust, angle = np.empty((n, k_out)), np.empty((n, k_out))
    slew = np.empty((n, k_out), bool)
    for k in range(n):
        obs = plant.observation(k * dt, target, gust[k])
        act = plant.actuate(ctrl.command(obs), gust[k], current[k])
        out["eta"][k], out["tau_cmd"][k], out["tau_act"][k] = obs.eta, act.tau_cmd, act.tau_act
        T_ex[k], thrust[k], angle[k], slew[k] = act.T_ex, act.thrust, act.angle, act.at_slew_limit
        plant.advance(act)
    return DPRun(np.arange(n) * dt, out["eta"], out["tau_cmd"], out["tau_act"], T_ex, thrust,
                 angle, slew, dt)
