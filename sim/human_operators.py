"""Virtual helmsmen with human limits, vectorised over trials (Hasegawa 1982, ch. 2.3-2.4).

Two styles of steering, each adapted to the ship as ch. 2.3.2 says a person adapts:

- **linear** (McRuer type): delta* = Kp (1 + TL s) e^(-tau s) / (1 + TN s) e + n.
  The person puts the crossover omega_c at the frequency where ship + gear need the
  least lead (omega_theta_c, ch. 2.3.2 and Figs. 2.10-2.15), scaled by a personal
  factor, and supplies the lead that gives the phase margin they aim at - but never
  more than their own maximum (about 30 deg, at most about 60 deg: ch. 2.3.2). The lead
  is the net phase of G_H at omega_c, i.e. after their own reaction delay tau and
  neuromuscular lag TN, which is why a human's lead falls off above about 0.5 rad/s
  and turns into lag above 1 rad/s (ch. 2.3.2). Kp makes the loop gain 1 at omega_c.
- **bangbang** and **bangbang_deadzone** (the SR151 helmsmen of Figs. 2.17-2.18):
  the helm is put over to +-amplitude when the switching signal
  s = e - Tr r_obs (seen after the reaction delay) passes +-(deadzone + hysteresis),
  and back to midships, for the dead-zone style, when |s| falls below
  deadzone - hysteresis. Tr is the rate weight a person gives the rate-of-turn
  indicator; it is adapted like the linear helmsman's lead, within the same limit.
  The amplitude is the ship's half loop width delta_c (the least rudder that checks a
  swing of an unstable ship, (AII.1)) plus a personal extra, within the rudder limit.

The discrete laws are elementwise IEEE arithmetic on arrays over trials, with every
coefficient computed once per trial in plain Python (``math``); a single helmsman
(:class:`HumanHelmsman`, the per-trial controller of ``simulate``) is the batch of one,
so a trial run alone and the same trial in a batch give the same commands to the bit.

The remnant is first-order filtered white noise, as for the other virtual helmsmen
(sim.controllers), drawn from the trial's generator in the same order.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from functools import lru_cache

import numpy as np

from .controllers import ControllerError, Observation
from .frequency import phase_compensation, plant_phase, plant_response
from .ship import ShipParams, loop_width
from .units import DEG

__all__ = ["STYLES", "HumanTraits", "Adapted", "adapt", "HumanHelmsmen", "HumanHelmsman",
           "wrap_errors", "MAX_NET_LEAD_DEG", "CROSSOVER_BAND"]

STYLES = ("linear", "bangbang", "bangbang_deadzone")
MAX_NET_LEAD_DEG = 85.0
"""Phase of the lead element (1 + TL s) is capped here: a lead a person can still time."""
CROSSOVER_BAND = (0.02, 0.5)
"""rad/s: where a person can place a crossover and still supply lead (ch. 2.3.2)."""
_REMNANT_CHUNK = 4096


@dataclass(frozen=True)
class HumanTraits:
    """One person's steering traits (SI; angles in rad). See sim.population for the
    distributions they are drawn from and their sources."""

    kind = "human"
    style: str = "linear"
    lead_max_rad: float = 30.0 * DEG
    margin_rad: float = 30.0 * DEG
    tau_s: float = 0.33
    TN_s: float = 0.15
    crossover_scale: float = 1.0
    remnant_rms_rad: float = 1.0 * DEG
    remnant_omega_radps: float = 2.0
    extra_rudder_rad: float = 5.0 * DEG
    deadzone_rad: float = 1.25 * DEG
    hysteresis_rad: float = 0.25 * DEG
    drawn_as: str = ""
    """Where the traits came from when drawn from a population (sim.population:
    ``population 2026, participant 3``); empty for traits given by hand."""

    def __post_init__(self):
        if self.style not in STYLES:
            raise ControllerError(f"human helmsman: style must be one of {list(STYLES)}, "
                                  f"got {self.style!r}")
        for name in ("lead_max_rad", "margin_rad", "tau_s", "remnant_rms_rad",
                     "deadzone_rad", "hysteresis_rad"):
            _finite(name, getattr(self, name), 0.0, strict=False)
        for name in ("TN_s", "crossover_scale", "remnant_omega_radps", "extra_rudder_rad"):
            _finite(name, getattr(self, name), 0.0, strict=True)
        if self.lead_max_rad > MAX_NET_LEAD_DEG * DEG:
            raise ControllerError(f"human helmsman: lead_max must be <= {MAX_NET_LEAD_DEG:g} deg, "
                                  f"got {self.lead_max_rad / DEG:g} deg")
        if self.style == "bangbang_deadzone" and not self.deadzone_rad > self.hysteresis_rad:
            raise ControllerError("human helmsman: a dead-zone bang-bang helmsman needs "
                                  "deadzone > hysteresis")


    def to_dict(self) -> dict:
        d = {"kind": self.kind, **asdict(self)}
        if not self.drawn_as:          # as in sidecars written before populations
            del d["drawn_as"]
        return d

    def build(self, ship: ShipParams, dt: float) -> "HumanHelmsman":
        return HumanHelmsman(self, ship, dt)


def _finite(name, value, minimum, strict):
    ok = (not isinstance(value, bool) and isinstance(value, (int, float))
          and math.isfinite(value) and (value > minimum if strict else value >= minimum))
    if not ok:
        raise ControllerError(f"human helmsman: {name} must be a finite number "
                              f"{'>' if strict else '>='} {minimum:g}, got {value!r}")


@dataclass(frozen=True)
class Adapted:
    """The steering law one person settles on for one ship (all plain floats).

    ``omega_c`` is the intended crossover (rad/s), ``lead_rad`` the net lead of G_H
    there (after delay and lag) and ``T_lead`` the lead time constant (TL of the linear
    law, Tr of the bang-bang law), ``Kp`` the linear gain, ``delay_steps`` the
    reaction delay in whole steps; the remaining fields are the discrete coefficients.
    """

    style: str
    omega_c: float
    omega_theta_c: float
    theta_c: float
    lead_wanted_rad: float
    lead_rad: float
    T_lead: float
    Kp: float
    delay_steps: int
    b0: float
    b1: float
    a1: float
    remnant_a: float
    remnant_b: float
    remnant_rms: float
    amplitude: float
    switch_on: float
    switch_off: float
    dt: float
    TN: float

    @property
    def lead_limited(self) -> bool:
        """The person wanted more lead than they can give."""
        return self.lead_wanted_rad > self.lead_rad + 1e-12

    def describing_function(self, omega) -> np.ndarray:
        """Continuous G_H(j omega) of the linear law (delay in whole steps)."""
        s = 1j * np.asarray(omega, float)
        tau = self.delay_steps * self.dt
        return self.Kp * (1 + self.T_lead * s) * np.exp(-s * tau) / (1 + self.TN * s)


@lru_cache(maxsize=4096)
def _least_lag(ship: ShipParams):
    """theta_c and its frequency (sim.frequency), once per ship: every participant of a
    study adapts to the same ships."""
    return phase_compensation(ship)


def adapt(traits: HumanTraits, ship: ShipParams, dt: float) -> Adapted:
    """The steering law of ``traits`` for ``ship`` at time step ``dt`` (s), ch. 2.3.2.

    omega_c = crossover_scale x omega_theta_c (the frequency of least lag of ship + gear,
    sim.frequency), clipped to :data:`CROSSOVER_BAND`. The lead wanted is the lead the
    plant needs there (its lag beyond 180 deg) plus the margin aimed at; the lead given
    is that, at most ``lead_max`` and at least 0. TL solves
    atan(omega_c TL) = lead + omega_c tau + atan(omega_c TN) (linear) or
    atan(omega_c Tr) = lead + omega_c tau (bang-bang), capped at 85 deg.
    """
    if not (isinstance(dt, float) and 0 < dt <= 1):
        raise ControllerError(f"time step dt must be in (0, 1] s, got {dt!r}")
    pc = _least_lag(ship)
    w = min(max(traits.crossover_scale * pc.omega, CROSSOVER_BAND[0]), CROSSOVER_BAND[1])
    need = -(float(plant_phase(ship, w)) + math.pi)         # lead the plant needs at w
    wanted = need + traits.margin_rad
    lead = min(max(wanted, 0.0), traits.lead_max_rad)
    n_delay = int(round(traits.tau_s / dt))
    tau = n_delay * dt
    linear = traits.style == "linear"
    own_lag = w * tau + (math.atan(w * traits.TN_s) if linear else 0.0)
    angle = min(max(lead + own_lag, 0.0), MAX_NET_LEAD_DEG * DEG)
    lead = angle - own_lag
    T_lead = math.tan(angle) / w
    plant_gain = float(abs(plant_response(ship, w)))
    Kp = math.hypot(1.0, w * traits.TN_s) / (plant_gain * math.hypot(1.0, w * T_lead))
    # Tustin (bilinear) of Kp (1 + TL s)/(1 + TN s): y_k = b0 u_k + b1 u_k-1 - a1 y_k-1
    cL, cN = 2.0 * T_lead / dt, 2.0 * traits.TN_s / dt
    b0, b1, a1 = Kp * (1.0 + cL) / (1.0 + cN), Kp * (1.0 - cL) / (1.0 + cN), (1.0 - cN) / (1.0 + cN)
    amplitude = min(loop_width(ship.K, ship.alpha) / 2.0 + traits.extra_rudder_rad, ship.rudder_max)
    ra = math.exp(-traits.remnant_omega_radps * dt)
    rb = traits.remnant_rms_rad * math.sqrt(1.0 - ra * ra)
    if traits.style == "bangbang_deadzone":
        on, off = traits.deadzone_rad + traits.hysteresis_rad, traits.deadzone_rad - traits.hysteresis_rad
    else:
        on, off = traits.hysteresis_rad, -1.0          # never back to midships
    return Adapted(traits.style, w, pc.omega, pc.theta_c, wanted, lead, T_lead, Kp, n_delay, b0, b1, a1,
                   ra, rb, traits.remnant_rms_rad, amplitude, on, off, dt, traits.TN_s)


def wrap_errors(course, heading) -> np.ndarray:
    """Heading errors course - heading wrapped to [-pi, pi) (rad), elementwise as
    sim.units.wrap_angle does for one."""
    return np.remainder(course - heading + math.pi, 2 * math.pi) - math.pi


class HumanHelmsmen:
    """Many human-limited helmsmen stepped together, one per trial.

    ``command(e, r_obs)`` takes the heading errors and the yaw rates the indicator
    shows (arrays over trials, rad and rad/s) and returns delta* (rad) for every trial.
    ``reset(rngs)`` starts every trial, with one generator per trial (the remnant).
    """

    def __init__(self, laws: list[Adapted]):
        if not laws:
            raise ControllerError("HumanHelmsmen needs at least one helmsman")
        self.laws = list(laws)
        col = lambda name: np.array([getattr(a, name) for a in laws], dtype=float)  # noqa: E731
        self.n = len(laws)
        self._b0, self._b1, self._a1 = col("b0"), col("b1"), col("a1")
        self._ra, self._rb, self._rms = col("remnant_a"), col("remnant_b"), col("remnant_rms")
        self._amp, self._on, self._off = col("amplitude"), col("switch_on"), col("switch_off")
        self._Tr = col("T_lead")
        self._linear = np.array([a.style == "linear" for a in laws])
        self._any_linear, self._any_relay = bool(self._linear.any()), bool((~self._linear).any())
        self._delay = np.array([a.delay_steps for a in laws], dtype=np.int64)
        self._ring = int(self._delay.max()) + 1
        self._idx = np.arange(self.n)
        self._rngs = None
        self._start()
        self._ready = not self._rms.any()      # with a remnant, reset(rngs) first

    def _start(self) -> None:
        n = self.n
        self._k = 0
        self._buf = np.zeros((self._ring, n))
        self._u1 = np.zeros(n)
        self._y1 = np.zeros(n)
        self._mode = np.zeros(n)
        self._noise = np.zeros(n)
        self._w = None

    def reset(self, rngs) -> None:
        """Back to the start; ``rngs`` is a list of numpy Generators, one per trial
        (needed when any remnant is nonzero)."""
        self._start()
        n = self.n
        self._rngs = rngs
        if self._rms.any():
            if rngs is None or len(rngs) != n:
                raise ControllerError("helmsmen with a remnant need one random generator each")
            self._noise = np.array([self._rms[j] * float(rngs[j].standard_normal())
                                    if self._rms[j] > 0 else 0.0 for j in range(n)])
            self._draw_chunk()
        self._ready = True

    def _draw_chunk(self) -> None:
        w = np.zeros((_REMNANT_CHUNK, self.n))
        for j in range(self.n):
            if self._rms[j] > 0:
                w[:, j] = self._rngs[j].standard_normal(_REMNANT_CHUNK)
        self._w, self._wi = w, 0

    def command(self, e: np.ndarray, r_obs: np.ndarray) -> np.ndarray:
        """delta* (rad) for step k from the errors and indicated rates of step k."""
        if not self._ready:
            raise ControllerError("helmsmen with a remnant: call reset(rngs) first")
        slot = self._k % self._ring
        signal = np.where(self._linear, e, e - self._Tr * r_obs)
        self._buf[slot] = signal
        seen = self._buf[(self._k - self._delay) % self._ring, self._idx]   # 0 before tau
        self._k += 1
        out = np.zeros(self.n)
        if self._any_linear:
            y = self._b0 * seen + self._b1 * self._u1 - self._a1 * self._y1
            self._u1, self._y1 = seen, y
            out = np.where(self._linear, y, out)
        if self._any_relay:
            mode = np.where(seen > self._on, 1.0, np.where(seen < -self._on, -1.0, self._mode))
            mode = np.where(np.abs(seen) < self._off, 0.0, mode)
            self._mode = mode
            out = np.where(self._linear, out, self._amp * mode)
        if self._w is not None:
            if self._wi >= _REMNANT_CHUNK:
                self._draw_chunk()
            self._noise = self._ra * self._noise + self._rb * self._w[self._wi]
            self._wi += 1
            out = out + self._noise
        return out


class HumanHelmsman:
    """One human-limited helmsman behind the per-trial controller interface
    (``reset(rng)``, ``command(obs)``): the batch of one, so it equals its trial in
    a batch to the bit."""

    kind = "human"

    def __init__(self, traits: HumanTraits, ship: ShipParams, dt: float):
        self.traits = traits
        self.law = adapt(traits, ship, dt)
        self._batch = HumanHelmsmen([self.law])
        self.raw = float("nan")

    def reset(self, rng: np.random.Generator | None = None) -> None:
        self._batch.reset(None if rng is None else [rng])

    def command(self, obs: Observation) -> float:
        e = wrap_errors(np.array([obs.course]), np.array([obs.heading]))
        return float(self._batch.command(e, np.array([obs.rate]))[0])

    def describing_function(self, omega) -> np.ndarray:
        return self.law.describing_function(omega)

    def params(self) -> dict:
        a = self.law
        return {"kind": self.kind, "style": a.style, "omega_c": a.omega_c, "lead_deg": a.lead_rad / DEG,
                "lead_wanted_deg": a.lead_wanted_rad / DEG, "T_lead": a.T_lead, "Kp": a.Kp,
                "tau": a.delay_steps * a.dt}
