"""A 3-DOF vessel for dynamic positioning, its azimuth thrusters and slowly varying
environmental loads, for the DP station (Ioki & Kajiwara name ship-motion
simulation as the next step).

Vessel (body axes x forward, y starboard, yaw clockwise; earth axes north, east):

    M nu' + D (nu - nu_c) = tau_thrusters + tau_env,   eta' = R(psi) nu

with nu = (u, v, r), eta = (north, east, psi), M = diag(m - X_u', m - Y_v', I_z - N_r')
(mass plus added mass), linear damping D acting on the velocity relative to the
current nu_c, and R the rotation from body to earth. Integrated by RK4 with
the forces held over a step.

Thrusters: each follows its command (thrust, azimuth) at most at its thrust rate and
slew rate (inside its sector it turns within the sector, otherwise the shorter way
round); while the commanded thrust is below
``hold_fraction`` of the thruster's maximum it keeps its azimuth (a thruster near zero
thrust needs no direction), which is how rate-limited thrusters follow the jumps of
a constrained optimum. The delivered force is (28) at the actual state.

Environment: wind force from the mean wind plus a Davenport gust series (sim.sea_spectra),
F = 1/2 rho_a C_w A (U + u(t))^2 from a fixed earth direction, no moment (documented
simplification); the current, from a fixed direction, enters through the damping. Its
speed varies slowly about the mean as a first-order Gauss-Markov process
c_k+1 = a c_k + sqrt(1 - a^2) sigma w_k, a = exp(-dt / T_c), stationary from the start
(``current_variation_mps`` = sigma, ``current_time_s`` = T_c; 0 = constant).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..disturbance import DisturbanceSpectrum, random_phase_series
from ..sea_spectra import davenport_gust_spectrum
from ..units import wrap_arg
from .thrusters import ThrusterLayout

__all__ = ["VesselParams", "VesselError", "Environment", "ThrusterBank", "Vessel",
           "wind_gust_series", "current_series"]


class VesselError(ValueError):
    """Vessel parameters are invalid, or a thruster layout does not fit the vessel."""


@dataclass(frozen=True)
class VesselParams:
    """A DP vessel (SI). ``M`` and ``D`` are diagonals (see the module docstring);
    ``tau_max`` is the largest (X, Y, N) command (N, N, N m); ``thrust_max_N`` the
    thrust of a thruster whose layout gives none; ``force_unit_N`` the allocator unit.
    The default is the shipped ``DP60`` (sim/data/dp_vessels.toml)."""

    M: tuple[float, float, float] = (4.2e6, 7.2e6, 1.35e9)
    D: tuple[float, float, float] = (4.0e4, 2.0e5, 4.0e7)
    length_m: float = 60.0
    beam_m: float = 14.0
    tau_max: tuple[float, float, float] = (3.0e5, 3.0e5, 6.0e6)
    thrust_max_N: float = 2.0e5
    force_unit_N: float = 1.0e5
    name: str = "DP60"
    description: str = ""

    def __post_init__(self):
        for name in ("M", "D", "tau_max"):
            vals = getattr(self, name)
            if len(vals) != 3 or not all(isinstance(v, (int, float)) and math.isfinite(v) and v > 0
                                         for v in vals):
                raise VesselError(f"vessel {self.name!r}: {name} must be three positive finite "
                                  f"numbers, got {vals!r}")
        for name in ("length_m", "beam_m", "thrust_max_N", "force_unit_N"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise VesselError(f"vessel {self.name!r}: {name} must be a positive finite "
                                  f"number, got {v!r}")

    def hull_outline(self) -> np.ndarray:
        """Hull polygon (x forward, y starboard, m from midships): a box with a pointed
        bow over the fore quarter, listed clockwise seen from above."""
        L, B = self.length_m, self.beam_m
        return np.array([[L / 2, 0.0], [L / 4, B / 2], [-L / 2, B / 2], [-L / 2, -B / 2],
                         [L / 4, -B / 2]])

    def check_layout(self, layout: ThrusterLayout) -> None:
        """VesselError unless every thruster lies inside the hull outline."""
        poly = self.hull_outline()
        for t in layout.thrusters:
            if not _inside(poly, t.x, t.y):
                raise VesselError(
                    f"thruster {t.name!r} of layout {layout.name!r} at x = {t.x:g} m, "
                    f"y = {t.y:g} m lies outside the hull of vessel {self.name!r} "
                    f"(length {self.length_m:g} m, beam {self.beam_m:g} m)")

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v)
                for k, v in ((f, getattr(self, f)) for f in self.__dataclass_fields__)}

    @classmethod
    def from_dict(cls, d: dict) -> "VesselParams":
        d = dict(d)
        for k in ("M", "D", "tau_max"):
            if k in d:
                d[k] = tuple(float(v) for v in d[k])
        return cls(**d)


def _inside(poly: np.ndarray, x: float, y: float) -> bool:
    """Point in (or on) a convex polygon listed in either orientation."""
    edges = np.roll(poly, -1, axis=0) - poly
    rel = np.array([x, y]) - poly
    cross = edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]
    return bool(np.all(cross >= -1e-9) or np.all(cross <= 1e-9))


@dataclass(frozen=True)
class Environment:
    """Mean wind (m/s, from ``wind_from_deg`` true), current (m/s towards
    ``current_to_deg``) and its slow variation (rms m/s, time constant s), wind drag
    C_w A (m^2), air density, gust surface drag k."""

    wind_mps: float = 0.0
    wind_from_deg: float = 0.0
    current_mps: float = 0.0
    current_to_deg: float = 90.0
    drag_area_m2: float = 600.0
    rho_air: float = 1.225
    gust_drag: float = 0.003
    current_variation_mps: float = 0.0
    current_time_s: float = 600.0
    name: str = "custom"
    description: str = ""

    def __post_init__(self):
        for k in ("wind_mps", "wind_from_deg", "current_mps", "current_to_deg", "drag_area_m2",
                  "rho_air", "gust_drag", "current_variation_mps", "current_time_s"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)):
                raise VesselError(f"weather {self.name!r}: {k} must be a finite number, got {v!r}")
        if self.current_time_s <= 0:
            raise VesselError(f"weather {self.name!r}: current_time_s must be > 0 s, "
                              f"got {self.current_time_s!r}")
        for k in ("wind_mps", "current_mps", "drag_area_m2", "rho_air", "gust_drag",
                  "current_variation_mps"):
            if getattr(self, k) < 0:
                raise VesselError(f"weather {self.name!r}: {k} must be >= 0, got {getattr(self, k)!r}")

    def wind_force_earth(self, gust_mps: float) -> np.ndarray:
        """Wind force (north, east, 0) in N for the mean wind plus gust ``gust_mps``."""
        speed = self.wind_mps + gust_mps
        F = 0.5 * self.rho_air * self.drag_area_m2 * speed * abs(speed)
        towards = math.radians(self.wind_from_deg) + math.pi
        return np.array([F * math.cos(towards), F * math.sin(towards), 0.0])

    def current_earth(self, speed_mps: float | None = None) -> np.ndarray:
        """Current velocity (north, east, 0) in m/s at ``speed_mps`` (default: the mean)."""
        c = math.radians(self.current_to_deg)
        v = self.current_mps if speed_mps is None else speed_mps
        return np.array([v * math.cos(c), v * math.sin(c), 0.0])

    def to_dict(self) -> dict:
        return {f: getattr(self, f) for f in self.__dataclass_fields__}


def wind_gust_series(env: Environment, duration_s: float, dt: float,
                     rng: np.random.Generator) -> np.ndarray:
    """Davenport gust u(t) (m/s) for the trial, seeded."""
    n = int(round(duration_s / dt))
    if env.wind_mps <= 0:
        return np.zeros(n)
    omega = np.arange(0, 20001) * 5e-4
    S = davenport_gust_spectrum(omega, env.wind_mps, env.gust_drag)
    spec = DisturbanceSpectrum(omega, S, np.zeros_like(S), 0.0, 0.0, 0.0)
    return random_phase_series(spec, duration_s, dt, rng)


def current_series(env: Environment, duration_s: float, dt: float,
                   rng: np.random.Generator) -> np.ndarray:
    """Current speed c_k (m/s) for the trial: the mean plus the seeded Gauss-Markov
    variation of the module docstring."""
    n = int(round(duration_s / dt))
    if env.current_variation_mps <= 0 or n == 0:
        return np.full(n, float(env.current_mps))
    a = math.exp(-dt / env.current_time_s)
    w = rng.standard_normal(n)
    x = np.empty(n)
    x[0] = env.current_variation_mps * w[0]
    b = math.sqrt(1 - a * a) * env.current_variation_mps
    for k in range(1, n):
        x[k] = a * x[k - 1] + b * w[k]
    return env.current_mps + x


@dataclass
class ThrusterBank:
    """Actual thrust and azimuth of each thruster, following commands under rate limits.
    A thruster's maximum thrust is its layout's ``thrust_max`` when finite, else
    ``thrust_max``; its thrust rate is ``thrust_rate_max`` of that maximum per second."""

    layout: ThrusterLayout
    thrust_max: float = 2.0e5
    hold_fraction: float = 0.02
    thrust: np.ndarray = field(default=None)
    angle: np.ndarray = field(default=None)
    at_slew_limit: np.ndarray = field(default=None)

    def __post_init__(self):
        n = self.layout.n
        self.thrust = np.zeros(n)
        self.angle = np.array([t.center for t in self.layout.thrusters])
        self.at_slew_limit = np.zeros(n, bool)
        self.slew = np.array([t.slew_rate_max for t in self.layout.thrusters])
        own = np.array([t.thrust_max for t in self.layout.thrusters])
        self.thrust_limit = np.where(np.isfinite(own), own, self.thrust_max)
        rate = np.array([t.thrust_rate_max for t in self.layout.thrusters])
        self.thrust_rate = np.where(np.isfinite(rate), rate * self.thrust_limit, np.inf)
        self.pos = np.array([[t.x, t.y] for t in self.layout.thrusters])
        self.centers = np.array([t.center for t in self.layout.thrusters])
        self.theta_max = np.array([t.theta_max for t in self.layout.thrusters])

    def follow(self, thrust_cmd: np.ndarray, angle_cmd: np.ndarray, dt: float) -> None:
        """Move towards the commands (thrust in N, angles in rad) for one step."""
        cmd = np.minimum(np.asarray(thrust_cmd, float), self.thrust_limit)
        rel_cur, rel_tgt = wrap_arg(self.angle - self.centers), wrap_arg(np.asarray(angle_cmd) - self.centers)
        inside = (np.abs(rel_cur) <= self.theta_max + 1e-9) & (np.abs(rel_tgt) <= self.theta_max + 1e-9)
        # inside its sector a thruster turns within the sector (never through the
        # forbidden side, even for a 180 deg flip); otherwise the shorter way round
        turn = np.where(inside, rel_tgt - rel_cur, wrap_arg(rel_tgt - rel_cur))
        turn = np.where(cmd < self.hold_fraction * self.thrust_limit, 0.0, turn)
        limit = self.slew * dt
        self.at_slew_limit = np.abs(turn) > limit + 1e-12
        self.angle = self.angle + np.clip(turn, -limit, limit)
        dth = np.clip(cmd - self.thrust, -self.thrust_rate * dt, self.thrust_rate * dt)
        self.thrust = self.thrust + dth

    def force(self) -> np.ndarray:
        """(X, Y, N) delivered at the actual state, (26)-(28)."""
        Xi = self.thrust * np.cos(self.angle)
        Yi = self.thrust * np.sin(self.angle)
        return np.array([Xi.sum(), Yi.sum(), np.sum(-Xi * self.pos[:, 1] + Yi * self.pos[:, 0])])


class Vessel:
    """State eta = (north, east, psi) and nu = (u, v, r); ``step(tau, dt, env_force)``."""

    def __init__(self, params: VesselParams = VesselParams(), eta0=(0.0, 0.0, 0.0)):
        self.p = params
        self.M = np.asarray(params.M, float)
        self.D = np.asarray(params.D, float)
        self.eta = np.asarray(eta0, float).copy()
        self.nu = np.zeros(3)

    @staticmethod
    def rotation(psi: float) -> np.ndarray:
        c, s = math.cos(psi), math.sin(psi)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def _rhs(self, eta, nu, tau, current_earth):
        R = self.rotation(eta[2])
        nu_c = R.T @ current_earth
        nu_dot = (tau - self.D * (nu - nu_c)) / self.M
        return R @ nu, nu_dot

    def step(self, tau_body: np.ndarray, dt: float, wind_earth: np.ndarray,
             current_earth: np.ndarray) -> None:
        """Advance one dt with thruster force ``tau_body`` (body, N and N m), a wind force
        (earth, N) and a current velocity (earth, m/s), all held over the step."""
        def total(eta):
            return tau_body + self.rotation(eta[2]).T @ wind_earth

        e0, n0 = self.eta, self.nu
        k1e, k1n = self._rhs(e0, n0, total(e0), current_earth)
        k2e, k2n = self._rhs(e0 + dt / 2 * k1e, n0 + dt / 2 * k1n, total(e0 + dt / 2 * k1e), current_earth)
        k3e, k3n = self._rhs(e0 + dt / 2 * k2e, n0 + dt / 2 * k2n, total(e0 + dt / 2 * k2e), current_earth)
        k4e, k4n = self._rhs(e0 + dt * k3e, n0 + dt * k3n, total(e0 + dt * k3e), current_earth)
        self.eta = e0 + dt / 6 * (k1e + 2 * k2e + 2 * k3e + k4e)
        self.nu = n0 + dt / 6 * (k1n + 2 * k2n + 2 * k3n + k4n)
