"""Dynamic positioning: the plant a DP trial steps (vessel, rate-limited thrusters,
allocator, weather), the automatic PID station-keeping controller, and a headless
closed-loop run.

One step of :class:`DPPlant` at t_k (what a DP trial logs as row k):

1. a commander (the automatic controller, or a person at the station) gives the
   force command tau_cmd = (X, Y, N) in body axes (N, N, N m);
2. the allocator turns tau_cmd / force_unit into the extended thrust vector T_ex
   ((2), (11)); its thrusts times force_unit and its angles are the thruster
   commands;
3. the thrusters follow the commands at most at their slew and thrust rates
   (sim.vessel.ThrusterBank: this is how the rate-limited thrusters follow the
   allocator's jumps; a thruster whose actual azimuth lags its command by more
   than one step's slew is *at the slew limit*);
4. the force delivered at the actual thruster state, tau_act ((26)-(28)), and the
   wind force (mean + gust u_k) and the current (speed c_k) act on the vessel over
   [t_k, t_k+1).

Controller (body axes): with the earth-frame error e = eta_target - eta rotated into
body axes, e_b = R(psi)^T e (heading error wrapped),

    tau = Kp e_b + Ki integral(e_b) - Kd nu - R(psi)^T F_wind,

with the gains from a chosen bandwidth omega_n and damping zeta on the vessel's
diagonal M and D: Kp = M omega_n^2, Kd = 2 zeta omega_n M - D (at least 0), Ki = Kp
omega_n / 4 (the closed loop s^3 + 2 zeta omega_n s^2 + omega_n^2 s + omega_n^3 / 4 is
stable for zeta > 1/8 by Routh). The last term is the wind feed-forward of a DP
system with a wind sensor, low-pass filtered with time constant
``wind_filter_s`` so that the thrusters do not chase every gust (off with
``wind_feedforward=False``); the integral takes up the current. tau is scaled down uniformly if it exceeds the vessel's
``tau_max`` in any axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .vessel import (Environment, ThrusterBank, Vessel, VesselParams, current_series,
                     wind_gust_series)

__all__ = ["DPObservation", "DPController", "DPPlant", "Actuation", "DPRun", "run_dp"]


@dataclass(frozen=True)
class DPObservation:
    """What a DP commander sees at t (s): eta = (north m, east m, psi rad), nu =
    (u m/s, v m/s, r rad/s), the target eta and the wind force (north N, east N, 0)."""

    t: float
    eta: np.ndarray
    nu: np.ndarray
    target: np.ndarray
    wind: np.ndarray

    @property
    def offset(self) -> np.ndarray:
        """Vessel minus target: (north m, east m, heading rad wrapped to [-pi, pi))."""
        d = self.eta - self.target
        d[2] = math.remainder(d[2], 2 * math.pi)
        return d


class DPController:
    """Automatic PID station keeping (module docstring). ``command(obs)`` gives tau (N)."""

    kind = "auto_dp"

    def __init__(self, params: VesselParams, dt: float, omega_n: float = 0.06,
                 zeta: float = 0.9, wind_feedforward: bool = True, wind_filter_s: float = 20.0):
        M, D = np.asarray(params.M), np.asarray(params.D)
        self.omega_n, self.zeta, self.dt = omega_n, zeta, dt
        self.wind_feedforward = bool(wind_feedforward)
        self.wind_filter_s = wind_filter_s
        self.wind = None
        self.Kp = M * omega_n**2
        self.Kd = np.maximum(2 * zeta * omega_n * M - D, 0.0)
        self.Ki = self.Kp * omega_n / 4
        self.tau_max = np.asarray(params.tau_max, float)
        self.integral = np.zeros(3)

    def reset(self, rng: np.random.Generator | None = None) -> None:
        self.integral = np.zeros(3)
        self.wind = None

    def command(self, obs: DPObservation) -> np.ndarray:
        e = -obs.offset
        Rt = Vessel.rotation(obs.eta[2]).T
        e_b = Rt @ e
        self.integral += e_b * self.dt
        tau = self.Kp * e_b + self.Ki * self.integral - self.Kd * obs.nu
        if self.wind_feedforward:
            w = np.asarray(obs.wind, float)
            self.wind = w.copy() if self.wind is None else \
                self.wind + (w - self.wind) * min(1.0, self.dt / self.wind_filter_s)
            tau = tau - Rt @ self.wind
        over = np.max(np.abs(tau) / self.tau_max)
        return tau / over if over > 1 else tau

    def params(self) -> dict:
        return {"kind": self.kind, "omega_n": self.omega_n, "zeta": self.zeta,
                "wind_feedforward": self.wind_feedforward, "wind_filter_s": self.wind_filter_s}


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
        return np.degrees(np.remainder(self.eta[:, 2] - target[2] + np.pi, 2 * np.pi) - np.pi)

    def energy(self) -> float:
        """J = integral ||T_ex|| dt (25), allocator units."""
        return float(np.sum(np.linalg.norm(self.T_ex, axis=1)) * self.dt)

    def time_at_slew_limit_s(self) -> float:
        return float(np.sum(self.at_slew_limit) * self.dt / self.at_slew_limit.shape[1])


def run_dp(allocator, env: Environment, duration_s: float = 600.0, dt: float = 0.1,
           seed: int = 0, target=(0.0, 0.0, 0.0), eta0=(0.0, 0.0, 0.0),
           params: VesselParams = VesselParams()) -> DPRun:
    """Closed-loop automatic DP with ``allocator`` (positions of its layout in m),
    without a log (the trial runner logs the same loop: experiments.dp_session)."""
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
