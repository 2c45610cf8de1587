"""Automatic DP station keeping: a PID on the body-axis position and heading error
with a low-passed wind feed-forward.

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
from dataclasses import asdict, dataclass

import numpy as np

from .vessel import Vessel, VesselParams

__all__ = ["DPObservation", "DPController", "DPControllerParams"]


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


@dataclass(frozen=True)
class DPControllerParams:
    """The automatic controller's settings: bandwidth ``omega_n`` (rad/s) and damping
    ``zeta`` of the closed loop, the wind feed-forward and its filter time (s)."""

    omega_n: float = 0.06
    zeta: float = 0.9
    wind_feedforward: bool = True
    wind_filter_s: float = 20.0
    kind = "auto_dp"

    def __post_init__(self):
        for name in ("omega_n", "zeta", "wind_filter_s"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (
                    math.isfinite(v) and v > 0):
                raise ValueError(f"automatic DP: {name} must be a finite number > 0, got {v!r}")
        if not isinstance(self.wind_feedforward, bool):
            raise ValueError(f"automatic DP: wind_feedforward must be true or false, got "
                             f"{self.wind_feedforward!r}")

    def to_dict(self) -> dict:
        return {"kind": self.kind, **asdict(self)}

    def build(self, vessel: VesselParams, dt: float) -> "DPController":
        ctrl = DPController(vessel, dt, self.omega_n, self.zeta, self.wind_feedforward,
                            self.wind_filter_s)
        ctrl.reset()
        return ctrl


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


