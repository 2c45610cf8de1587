"""Automatic dynamic positioning: a PID station-keeping controller producing tau, and a
headless closed-loop run with any allocator (groundwork for the DP station).

Controller (body axes): with the earth-frame error e = eta_target - eta rotated into
body axes, e_b = R(psi)^T e (heading error wrapped),

    tau = Kp e_b + Ki integral(e_b) - Kd nu,

with the gains from a chosen bandwidth omega_n and damping zeta on the vessel's
diagonal M and D: Kp = M omega_n^2, Kd = 2 zeta omega_n M - D (at least 0), Ki = Kp omega_n / 10.
tau is scaled down uniformly if it exceeds ``tau_max`` in any axis.

Allocation: tau is divided by ``force_unit`` (N per allocator unit) and handed to the
allocator; its thrusts times ``force_unit`` are the thruster commands, its angles the
azimuth commands, which the rate-limited ThrusterBank follows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .vessel import Environment, ThrusterBank, Vessel, VesselParams, wind_gust_series

__all__ = ["DPController", "DPRun", "run_dp"]


class DPController:
    def __init__(self, params: VesselParams, omega_n: float = 0.06, zeta: float = 0.9,
                 tau_max=(3.0e5, 3.0e5, 6.0e6)):
        M, D = np.asarray(params.M), np.asarray(params.D)
        self.Kp = M * omega_n**2
        self.Kd = np.maximum(2 * zeta * omega_n * M - D, 0.0)
        self.Ki = self.Kp * omega_n / 10
        self.tau_max = np.asarray(tau_max, float)
        self.integral = np.zeros(3)

    def command(self, eta, nu, target, dt: float) -> np.ndarray:
        e = np.asarray(target, float) - eta
        e[2] = math.remainder(e[2], 2 * math.pi)
        R = Vessel.rotation(eta[2])
        e_b = R.T @ e
        self.integral += e_b * dt
        tau = self.Kp * e_b + self.Ki * self.integral - self.Kd * nu
        over = np.max(np.abs(tau) / self.tau_max)
        return tau / over if over > 1 else tau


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
           params: VesselParams = VesselParams(), force_unit: float = 1.0e5,
           thrust_max: float = 2.0e5) -> DPRun:
    """Closed-loop automatic DP with ``allocator`` (positions of its layout in m)."""
    n = int(round(duration_s / dt))
    vessel = Vessel(params, eta0)
    ctrl = DPController(params)
    bank = ThrusterBank(allocator.layout, thrust_max=thrust_max)
    gust = wind_gust_series(env, duration_s, dt, np.random.default_rng(seed))
    wdir = math.radians(env.wind_from_deg) + math.pi           # blowing towards
    cdir = math.radians(env.current_to_deg)
    current = np.array([env.current_mps * math.cos(cdir), env.current_mps * math.sin(cdir), 0.0])
    k_out = allocator.layout.n
    out = {k: np.empty((n, 3)) for k in ("eta", "tau_cmd", "tau_act")}
    T_ex = np.empty((n, 2 * k_out))
    thrust, angle = np.empty((n, k_out)), np.empty((n, k_out))
    slew = np.empty((n, k_out), bool)
    for k in range(n):
        tau = ctrl.command(vessel.eta, vessel.nu, target, dt)
        a = allocator.allocate(tau / force_unit)
        bank.follow(a.thrust * force_unit, np.radians(a.angle_deg), dt)
        act = bank.force()
        speed = env.wind_mps + gust[k]
        F = 0.5 * env.rho_air * env.drag_area_m2 * speed * abs(speed)
        wind = np.array([F * math.cos(wdir), F * math.sin(wdir), 0.0])
        out["eta"][k], out["tau_cmd"][k], out["tau_act"][k] = vessel.eta, tau, act
        T_ex[k], thrust[k], angle[k], slew[k] = a.T_ex, bank.thrust, bank.angle, bank.at_slew_limit
        vessel.step(act, dt, wind, current)
    return DPRun(np.arange(n) * dt, out["eta"], out["tau_cmd"], out["tau_act"], T_ex, thrust,
                 angle, slew, dt)
