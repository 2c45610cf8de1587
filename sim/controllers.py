"""Helm controllers: virtual helmsmen and the PD autopilot, behind one interface.

Every controller - a model or the human at the pygame helm - is an object with
``reset(rng)`` and ``command(obs) -> delta*`` called once per simulation step, so
a trial runs identically with a human or a model.

Sign convention (Fig. 2.7 of the seed): the heading error is
``e = ordered course - heading`` (wrapped to [-pi, pi)), and the helmsman's
describing function G_H maps e to the commanded rudder, delta* = G_H e + n
(n: remnant). With this convention a PD helmsman is delta* = Kp (e + TD de/dt) =
Kp (e - TD r) on a constant course, which is the seed's autopilot
Kp (1 + TD s) of Appendix IV and ch. 4.2, and the identification (2.6)
G_H = Phi_i,delta* / Phi_i,e gives G_H itself.

Controllers:

- :class:`PDAutopilot` - delta* = Kp (e - TD r_obs) (Appendix IV, (4.1)).
- :class:`PDHelmsman` - the same law with a reaction delay and a remnant.
- :class:`McRuerHelmsman` - delta* = Kp (1 + TL s)/(1 + TI s) e^(-tau s) /
  (1 + TN s) e + n: lead-lag equalisation, reaction delay tau, neuromuscular lag
  TN, remnant n = first-order filtered white noise of set rms.

Their parameters, validated once and with the gains tuned for a ship where not
given, are the typed dataclasses of sim.operator_params.

``r_obs`` is the yaw rate a rate-of-turn indicator shows (ship rate plus the output
disturbance). The linear parts are discretised by Tustin's rule at the trial's dt;
:meth:`describing_function` returns the continuous-time G_H(j omega) they
approximate (the delay is a whole number of steps).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .core import DEFAULT_DT
from .frequency import phase_compensation, plant_response
from .ship import ShipParams
from .units import DEG, wrap_angle, wrap_arg

__all__ = [
    "Observation",
    "PDAutopilot",
    "PDHelmsman",
    "McRuerHelmsman",
    "tune_lead",
    "tustin_lead_lag",
    "ControllerError",
]


class ControllerError(ValueError):
    """A controller parameter is out of range or unknown."""


@dataclass(frozen=True)
class Observation:
    """What a helmsman sees at a step. Angles in rad, rates in rad/s, time in s."""

    t: float
    heading: float
    course: float
    rate: float
    rudder: float

    @property
    def error(self) -> float:
        """Heading error e = ordered course - heading, wrapped (rad) (Fig. 2.7)."""
        return wrap_angle(self.course - self.heading)


def _check(name: str, value: float, ok: bool, rule: str) -> float:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and ok):
        raise ControllerError(f"controller parameter {name} {rule}, got {value!r}")
    return float(value)


class _Remnant:
    """First-order filtered white noise with stationary rms ``rms`` (rad) and corner
    ``omega`` (rad/s): n_k+1 = a n_k + b w_k, a = exp(-omega dt), b = rms sqrt(1-a^2)."""

    def __init__(self, rms: float, omega: float, dt: float):
        self.rms = _check("remnant_rms", rms, rms >= 0, "must be >= 0 rad")
        _check("remnant_omega", omega, omega > 0, "must be > 0 rad/s")
        self.a = math.exp(-omega * dt)
        self.b = rms * math.sqrt(1 - self.a**2)
        self.rng = None
        self.value = 0.0

    def reset(self, rng: np.random.Generator | None):
        self.rng = rng
        self._buf, self._i = np.empty(0), 0
        self.value = 0.0
        if self.rms > 0:
            if rng is None:
                raise ControllerError("a helmsman with a remnant needs a random generator")
            self.value = self.rms * float(rng.standard_normal())

    def step(self) -> float:
        if self.rms == 0:
            return 0.0
        if self._i >= self._buf.size:
            self._buf, self._i = self.rng.standard_normal(4096), 0
        self.value = self.a * self.value + self.b * float(self._buf[self._i])
        self._i += 1
        return self.value


class _Delay:
    """Pure delay of n whole steps on a scalar signal (ring buffer)."""

    def __init__(self, n: int):
        self.n = n
        self.reset()

    def reset(self):
        self.buf = [0.0] * max(self.n, 1)
        self.i = 0

    def __call__(self, x: float) -> float:
        if self.n == 0:
            return x
        y = self.buf[self.i]
        self.buf[self.i] = x
        self.i = (self.i + 1) % self.n
        return y


class PDAutopilot:
    """PD autopilot delta* = W(Kp (e - TD r_obs)) of Appendix IV (Kp in rad/rad, TD in s),
    with an optional weather-adjust element W (sim.weather_adjust, ch. 5)."""

    kind = "autopilot"

    def __init__(self, Kp: float, TD: float, dt: float = DEFAULT_DT, weather_adjust=None):
        self.Kp = _check("Kp", Kp, Kp > 0, "must be > 0")
        self.TD = _check("TD", TD, TD >= 0, "must be >= 0 s")
        self.dt = dt
        self.raw = float("nan")
        self.weather_adjust = weather_adjust

    def reset(self, rng: np.random.Generator | None = None) -> None:
        if self.weather_adjust is not None:
            self.weather_adjust.reset()

    def command(self, obs: Observation) -> float:
        u = self.Kp * (obs.error - self.TD * obs.rate)
        return u if self.weather_adjust is None else float(self.weather_adjust(u))

    def describing_function(self, omega) -> np.ndarray:
        """G_H(j omega) = Kp (1 + j omega TD)."""
        return self.Kp * (1 + 1j * np.asarray(omega, float) * self.TD)

    def params(self) -> dict:
        d = {"kind": self.kind, "Kp": self.Kp, "TD": self.TD}
        if self.weather_adjust is not None:
            d["weather_adjust"] = self.weather_adjust.params()
        return d


class PDHelmsman(PDAutopilot):
    """PD helmsman: the autopilot law seen after a reaction delay ``tau`` (s), plus a
    remnant of rms ``remnant_rms`` (rad) low-passed at ``remnant_omega`` (rad/s)."""

    kind = "pd"

    def __init__(self, Kp: float, TD: float, dt: float = DEFAULT_DT, tau: float = 0.3,
                 remnant_rms: float = 0.0, remnant_omega: float = 2.0):
        super().__init__(Kp, TD, dt)
        self.tau = _check("tau", tau, tau >= 0, "must be >= 0 s")
        self._delay = _Delay(int(round(tau / dt)))
        self._remnant = _Remnant(remnant_rms, remnant_omega, dt)
        self.remnant_omega = remnant_omega

    def reset(self, rng: np.random.Generator | None = None) -> None:
        self._delay.reset()
        self._remnant.reset(rng)

    def command(self, obs: Observation) -> float:
        return self._delay(self.Kp * (obs.error - self.TD * obs.rate)) + self._remnant.step()

    def describing_function(self, omega) -> np.ndarray:
        w = np.asarray(omega, float)
        n = self._delay.n
        return super().describing_function(w) * np.exp(-1j * w * n * self.dt)

    def params(self) -> dict:
        return {**super().params(), "tau": self.tau, "remnant_rms": self._remnant.rms,
                "remnant_omega": self.remnant_omega}


class McRuerHelmsman:
    """McRuer-type operator Kp (1 + TL s)/(1 + TI s) e^(-tau s)/(1 + TN s) + remnant.

    Parameters are SI: Kp rad/rad, TL, TI, tau, TN in s, remnant_rms in rad,
    remnant_omega in rad/s. The rational part is discretised by Tustin's rule.
    """

    kind = "mcruer"

    def __init__(self, Kp: float, TL: float, TI: float = 1.0, tau: float = 0.3,
                 TN: float = 0.2, dt: float = DEFAULT_DT, remnant_rms: float = 0.0,
                 remnant_omega: float = 2.0):
        self.Kp = _check("Kp", Kp, Kp > 0, "must be > 0")
        self.TL = _check("TL", TL, TL >= 0, "must be >= 0 s")
        self.TI = _check("TI", TI, TI > 0, "must be > 0 s")
        self.tau = _check("tau", tau, tau >= 0, "must be >= 0 s")
        self.TN = _check("TN", TN, TN > 0, "must be > 0 s")
        self.dt = dt
        self.remnant_omega = remnant_omega
        self.raw = float("nan")
        self._delay = _Delay(int(round(tau / dt)))
        self._remnant = _Remnant(remnant_rms, remnant_omega, dt)
        self._ss = self._tustin()
        self._x = [0.0, 0.0]
        if remnant_rms == 0:          # usable at once; with a remnant, reset(rng) first
            self.reset(None)

    def _tustin(self):
        return tustin_lead_lag(self.Kp, self.TL, self.TI, self.TN, self.dt)

    def reset(self, rng: np.random.Generator | None = None) -> None:
        self._x = [0.0, 0.0]
        self._delay.reset()
        self._remnant.reset(rng)

    def command(self, obs: Observation) -> float:
        (a11, a12), (a21, a22) = self._ss[0]
        b1, b2 = self._ss[1]
        c1, c2 = self._ss[2]
        d = self._ss[3]
        u = self._delay(obs.error)
        x1, x2 = self._x
        y = c1 * x1 + c2 * x2 + d * u
        self._x = [a11 * x1 + a12 * x2 + b1 * u, a21 * x1 + a22 * x2 + b2 * u]
        return y + self._remnant.step()

    def describing_function(self, omega) -> np.ndarray:
        """Continuous G_H(j omega) with the delay rounded to whole steps."""
        s = 1j * np.asarray(omega, float)
        n = self._delay.n
        return (self.Kp * (1 + self.TL * s) / ((1 + self.TI * s) * (1 + self.TN * s))
                * np.exp(-s * n * self.dt))

    def params(self) -> dict:
        return {"kind": self.kind, "Kp": self.Kp, "TL": self.TL, "TI": self.TI,
                "tau": self.tau, "TN": self.TN, "remnant_rms": self._remnant.rms,
                "remnant_omega": self.remnant_omega}


def tustin_lead_lag(Kp: float, TL: float, TI: float, TN: float, dt: float):
    """Tustin's (bilinear) discretisation of Kp (1 + TL s)/((1 + TI s)(1 + TN s)) at step
    ``dt``, as ``(Ad, Bd, Cd, Dd)`` of plain floats (2 x 2, 2, 2, scalar).

    The same operations as scipy.signal's ``tf2ss`` (controllable canonical form of the
    normalised transfer function) and ``cont2discrete(..., method="bilinear")`` (the
    generalised bilinear transform with alpha = 1/2), written with numpy so the helmsman
    does not import scipy.signal (about 0.8 s); tests/test_controllers_tustin.py checks
    the bits against scipy.signal."""
    num = Kp * np.array([TL, 1.0])
    den = np.polymul([TI, 1.0], [TN, 1.0])
    num, den = num / den[0], den / den[0]
    if abs(num[0]) <= 1e-14:                      # tf2ss trims a vanishing lead term
        num = num[1:]
    num = np.hstack((np.zeros(3 - num.size), num))[None, :]
    A = np.r_[-np.array([den[1:]]), np.eye(1, 2)]
    B = np.eye(2, 1)
    C = num[:, 1:] - np.outer(num[:, 0], den[1:])
    D = num[:, :1]
    alpha = 0.5
    ima = np.eye(2) - alpha * dt * A
    Ad = np.linalg.solve(ima, np.eye(2) + (1.0 - alpha) * dt * A)
    Bd = np.linalg.solve(ima, dt * B)
    Cd = np.linalg.solve(ima.transpose(), C.transpose()).transpose()
    Dd = D + alpha * np.dot(C, Bd)
    return ([[float(v) for v in row] for row in Ad], [float(v) for v in Bd[:, 0]],
            [float(v) for v in Cd[0]], float(Dd[0, 0]))


def tune_lead(ship: ShipParams, margin_deg: float = 30.0, extra_lag_rad=lambda w: 0.0,
              band: tuple[float, float] = (0.05, 0.4)) -> tuple[float, float, float]:
    """Gains that put the crossover where the ship needs the least lead (ch. 2.3.2).

    The crossover omega_c is the frequency of theta_c (clipped to ``band``, rad/s);
    the lead at omega_c is the ship's required lead plus ``margin_deg`` plus
    ``extra_lag_rad(omega_c)`` (the helmsman's own delay and lags), at least 0 (a
    course-stable ship may need none: TD = 0), and Kp makes the loop gain 1 there. Returns (Kp, TD, omega_c) with TD = tan(lead)/omega_c.
    """
    pc = phase_compensation(ship)
    w = min(max(pc.omega, band[0]), band[1])
    plant = plant_response(ship, w)
    need = -(np.angle(plant) + math.pi)  # lead needed for -180 deg at w
    need = float(wrap_arg(need))
    lead = max(0.0, need + margin_deg * DEG + float(extra_lag_rad(w)))
    if lead >= 85 * DEG:
        raise ControllerError(
            f"ship {ship.name!r} needs {lead / DEG:.0f} deg of lead at {w:.3f} rad/s; "
            "no PD helmsman can supply that")
    TD = math.tan(lead) / w
    Kp = 1.0 / (abs(plant) * math.hypot(1.0, w * TD))
    return Kp, TD, w
