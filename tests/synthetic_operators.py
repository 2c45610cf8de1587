"""Test-only virtual helmsmen whose describing function is known analytically, for the
identification checks: any rational G(s) e^(-tau s) (a PID form with integral action,
for one), and a McRuer operator behind a dead band on the error and a rate limit on
its command (a nonlinear operator, to be flagged). They plug into the life cycle as a
trial's ``helm``, so the project's own simulator generates their trials
(:func:`simulate`); :func:`simulate_many` runs many seeds of one operator at once on
the project's batched core (experiments.kinds.course.batch_run, the same equations
vectorised over trials) with :class:`BatchedHelmsmen`, the same operators vectorised,
and analyses each trial's columns as its log would hold them (tested against
:func:`simulate` in tests/test_identification_quality.py)."""
from __future__ import annotations

import math

import numpy as np
from scipy.signal import cont2discrete, tf2ss

from shiphandling.sim.units import DEG


class LinearHelmsman:
    """delta* = num(s)/den(s) e^(-tau s) e + remnant (white noise low-passed at
    ``remnant_omega``, rms ``remnant_rms`` rad), discretised by Tustin's rule."""

    kind = "linear-test"

    def __init__(self, num, den, tau: float, dt: float = 0.05, remnant_rms: float = 0.0,
                 remnant_omega: float = 2.0):
        self.num, self.den, self.dt = np.atleast_1d(num), np.atleast_1d(den), dt
        self.n_delay = int(round(tau / dt))
        A, B, C, D = tf2ss(self.num, self.den)
        self.A, self.B, self.C, self.D, _ = cont2discrete((A, B, C, D), dt, method="bilinear")
        self.remnant_rms, self.a = remnant_rms, math.exp(-remnant_omega * dt)

    def reset(self, rng=None):
        self.x = np.zeros(self.A.shape[0])
        self.buf = [0.0] * max(self.n_delay, 1)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.n = self.remnant_rms * float(self.rng.standard_normal())

    def _linear(self, u: float) -> float:
        if self.n_delay:
            self.buf.append(u)
            u = self.buf.pop(0)
        y = float(self.C[0] @ self.x + self.D[0, 0] * u)
        self.x = self.A @ self.x + self.B[:, 0] * u
        return y

    def _remnant(self) -> float:
        if self.remnant_rms == 0:
            return 0.0
        self.n = self.a * self.n + self.remnant_rms * math.sqrt(1 - self.a**2) * float(
            self.rng.standard_normal())
        return self.n

    def command(self, obs) -> float:
        return self._linear(obs.error) + self._remnant()

    def describing_function(self, omega) -> np.ndarray:
        s = 1j * np.asarray(omega, float)
        return (np.polyval(self.num, s) / np.polyval(self.den, s)
                * np.exp(-s * self.n_delay * self.dt))

    def params(self) -> dict:
        return {"kind": self.kind, "num": self.num.tolist(), "den": self.den.tolist(),
                "tau": self.n_delay * self.dt, "remnant_rms": self.remnant_rms}


def pid_helmsman(Kp=2.0, TI_int=20.0, TD=8.0, TF=1.0, tau=0.5, **kw) -> LinearHelmsman:
    """A PID helmsman with integral action: Kp (1 + 1/(TI_int s) + TD s/(1 + TF s))
    e^(-tau s)."""
    # Kp [TI TF s^2 + TI s + TF s + 1 + TI TD s^2] / (TI s (1 + TF s))
    num = Kp * np.array([TI_int * TF + TI_int * TD, TI_int + TF, 1.0])
    den = np.array([TI_int * TF, TI_int, 0.0])
    return LinearHelmsman(num, den, tau, **kw)


def mcruer_linear(Kp, TL, TI=1.0, TN=0.2, tau=0.3, **kw) -> LinearHelmsman:
    """Kp (1 + TL s)/((1 + TI s)(1 + TN s)) e^(-tau s)."""
    return LinearHelmsman(Kp * np.array([TL, 1.0]), np.polymul([TI, 1.0], [TN, 1.0]), tau, **kw)


class NonlinearHelmsman(LinearHelmsman):
    """A McRuer operator that ignores errors inside +-``dead_band_deg`` and moves its
    command at most ``rate_limit_degps``: not a linear operator."""

    kind = "nonlinear-test"

    def __init__(self, linear: LinearHelmsman, dead_band_deg: float = 0.5,
                 rate_limit_degps: float = 3.0):
        self.__dict__.update(linear.__dict__)
        self.dead, self.rate = dead_band_deg * DEG, rate_limit_degps * DEG

    def reset(self, rng=None):
        super().reset(rng)
        self.out = 0.0

    def command(self, obs) -> float:
        e = obs.error
        e = 0.0 if abs(e) < self.dead else e - math.copysign(self.dead, e)
        want = self._linear(e)
        step = self.rate * self.dt
        self.out += max(-step, min(step, want - self.out))
        return self.out + self._remnant()


class OutputNonlinearHelmsman(LinearHelmsman):
    """The McRuer operator's command ``u`` (its lead filter and delay) through a static
    or hysteretic output nonlinearity, plus the remnant:

    - ``relay``: +-``amplitude`` by the sign of u, switching only when u crosses
      +-``hysteresis`` (0: a pure relay);
    - ``bangbang``: +-``amplitude`` beyond +-``dead_zone``, 0 inside (bang-bang helm
      with a dead zone);
    - ``saturation``: u clipped at +-``amplitude``.
    """

    def __init__(self, linear: LinearHelmsman, form: str, amplitude_deg: float,
                 hysteresis_deg: float = 0.0, dead_zone_deg: float = 0.0):
        self.__dict__.update(linear.__dict__)
        self.kind, self.form = f"{form}-test", form
        self.amp, self.hyst, self.dz = amplitude_deg * DEG, hysteresis_deg * DEG, dead_zone_deg * DEG

    def reset(self, rng=None):
        super().reset(rng)
        self.state = 1.0

    def output(self, u, state):
        """(command, new relay state) for the linear command u (floats or arrays)."""
        if self.form == "relay":
            state = np.where(u > self.hyst, 1.0, np.where(u < -self.hyst, -1.0, state))
            return self.amp * state, state
        if self.form == "bangbang":
            return self.amp * (np.sign(u) * (np.abs(u) > self.dz)), state
        return np.clip(u, -self.amp, self.amp), state

    def command(self, obs) -> float:
        out, self.state = self.output(self._linear(obs.error), self.state)
        return float(out) + self._remnant()


class DriftingHelmsman(LinearHelmsman):
    """The McRuer operator with its gain multiplied by ``factor`` ** (t / duration - 1/2):
    a factor of ``factor`` from the start of the trial to its end, the nominal gain at
    its middle (a helmsman who learns or tires)."""

    def __init__(self, linear: LinearHelmsman, factor: float, duration_s: float):
        self.__dict__.update(linear.__dict__)
        self.kind, self.factor, self.duration_s = "drifting-test", factor, duration_s

    def reset(self, rng=None):
        super().reset(rng)
        self.k = 0

    def gain(self, k):
        return self.factor ** (k * self.dt / self.duration_s - 0.5)

    def command(self, obs) -> float:
        out = self._linear(obs.error) * self.gain(self.k)
        self.k += 1
        return out + self._remnant()


NONLINEAR_FORMS = {
    # name -> (form, amplitude deg, hysteresis deg, dead zone deg), for A10-10's McRuer
    # gains: a relay of +-8 deg switching at +-0.3 deg of error (x Kp) with and
    # without hysteresis; bang-bang +-8 deg with a dead zone; saturation at about the
    # linear command's rms
    "relay": ("relay", 8.0, 0.0, 0.0),
    "relay-hysteresis": ("relay", 8.0, 0.3, 0.0),
    "bangbang-deadzone": ("bangbang", 8.0, 0.0, 0.5),
    "saturation": ("saturation", 1.5, 0.0, 0.0),
}


def operator_for(name: str, ship, remnant_deg: float = 0.0, duration_s: float = 600.0
                 ) -> LinearHelmsman:
    """``mcruer``, ``pid`` or ``nonlinear`` with the gains the project's McRuer operator
    would tune for ``ship`` (crossover at omega_theta_c, 30 deg margin), or one of
    :data:`NONLINEAR_FORMS` around that McRuer operator."""
    from shiphandling.sim.operator_params import McRuerParams

    m = McRuerParams().build(ship)
    kw = {"remnant_rms": remnant_deg * DEG}
    mcruer = mcruer_linear(m.Kp, m.TL, m.TI, m.TN, m.tau, **kw)
    if name == "mcruer":
        return mcruer
    if name == "pid":
        return pid_helmsman(Kp=m.Kp, TI_int=30.0, TD=m.TL, TF=m.TI, tau=0.5, **kw)
    if name == "nonlinear":
        return NonlinearHelmsman(mcruer)
    if name == "mcruer-small-lag":      # a lag TI of 0.3 s, of the delay's size
        s = McRuerParams(TI_s=0.3).build(ship)
        return mcruer_linear(s.Kp, s.TL, s.TI, s.TN, s.tau, **kw)
    if name == "mcruer-low-gain":       # crosses over well below omega_theta_c
        return mcruer_linear(m.Kp * 0.3, m.TL, m.TI, m.TN, m.tau, **kw)
    if name == "drifting":
        return DriftingHelmsman(mcruer, 2.0, duration_s)
    if name in NONLINEAR_FORMS:
        form, amp, hyst, dz = NONLINEAR_FORMS[name]
        return OutputNonlinearHelmsman(mcruer, form, amp, hyst * m.Kp, dz * m.Kp)
    raise ValueError(name)


def simulate(args) -> dict:
    """One trial of operator ``name`` through the life cycle (a log on disk, read back):
    the analysed signals and the log folder's analysis. ``args`` = (name, ship,
    duration_s, seed, remnant_deg, sea)."""
    import tempfile

    from shiphandling.experiments.trial_run import run_trial
    from shiphandling.experiments.trial_log import read_trial
    from shiphandling.shipdata.ships import load_ship

    name, ship_name, duration, seed, remnant_deg, sea = args
    ship = load_ship(ship_name)
    spec = trial_spec(name, ship, duration, seed, sea)
    helm = operator_for(name, ship, remnant_deg, duration)
    helm.reset(np.random.default_rng([seed, 77]))
    with tempfile.TemporaryDirectory() as tmp:
        log = read_trial(run_trial(spec, tmp, helm=helm)["path"])
    return _result(log.frame, spec, log.meta, helm, ship)


class BatchedHelmsmen:
    """``helms`` (one per trial, all of one form and one set of coefficients, each
    reset with its own generator) stepped together: the equations of
    :class:`LinearHelmsman` / :class:`NonlinearHelmsman` on arrays over the trials,
    with each trial's remnant drawn from its own generator in the same order."""

    _DRAWS = 4096

    def __init__(self, helms: list):
        h = helms[0]
        if any(type(x) is not type(h) or not np.array_equal(x.A, h.A) for x in helms):
            raise ValueError("BatchedHelmsmen needs operators of one form and coefficients")
        self.h, self.n = h, len(helms)
        self.x = np.zeros((h.A.shape[0], self.n))
        self.buf, self.at = np.zeros((max(h.n_delay, 1), self.n)), 0
        self.rngs = [x.rng for x in helms]
        self.noise = np.array([x.n for x in helms])
        self.draws, self.used = None, self._DRAWS
        self.out = np.zeros(self.n)
        self.state = np.ones(self.n)
        self.nonlinear = isinstance(h, NonlinearHelmsman)
        self.output = h.output if isinstance(h, OutputNonlinearHelmsman) else None
        self.k = 0

    def _normals(self) -> np.ndarray:
        if self.used == self._DRAWS:
            self.draws = np.stack([r.standard_normal(self._DRAWS) for r in self.rngs], axis=1)
            self.used = 0
        self.used += 1
        return self.draws[self.used - 1]

    def _linear(self, u: np.ndarray) -> np.ndarray:
        h = self.h
        if h.n_delay:
            u, self.buf[self.at] = self.buf[self.at].copy(), u
            self.at = (self.at + 1) % h.n_delay
        y = h.C[0] @ self.x + h.D[0, 0] * u
        self.x = h.A @ self.x + h.B[:, :1] * u
        return y

    def _remnant(self) -> np.ndarray:
        h = self.h
        if h.remnant_rms == 0:
            return 0.0
        self.noise = h.a * self.noise + h.remnant_rms * math.sqrt(1 - h.a**2) * self._normals()
        return self.noise

    def command(self, e: np.ndarray, rate: np.ndarray) -> np.ndarray:
        if self.output is not None:
            out, self.state = self.output(self._linear(e), self.state)
            return out + self._remnant()
        if isinstance(self.h, DriftingHelmsman):
            out = self._linear(e) * self.h.gain(self.k)
            self.k += 1
            return out + self._remnant()
        if not self.nonlinear:
            return self._linear(e) + self._remnant()
        h = self.h
        e = np.where(np.abs(e) < h.dead, 0.0, e - np.copysign(h.dead, e))
        want = self._linear(e)
        step = h.rate * h.dt
        self.out = self.out + np.clip(want - self.out, -step, step)
        return self.out + self._remnant()


def trial_spec(name, ship, duration, seed, sea):
    """The TrialSpec of one synthetic-operator trial (the disturbance its seed draws)."""
    from shiphandling.shipdata.seas import load_sea
    from shiphandling.specs.course import TrialSpec
    from shiphandling.specs.operators import operator_from_table

    return TrialSpec(study="identification", participant="P1", block="b", sequence=1,
                     trial=f"{name}-{seed}", ship=ship, sea=load_sea(sea), duration_s=duration,
                     run_in_s=60.0, seed=seed, disturbance="random",
                     operator=operator_from_table({"kind": "mcruer"}))


def _result(frame, spec, meta, helm, ship) -> dict:
    from shiphandling.analysis.helmsman.trial import analyze_trial

    after = frame["t_s"] >= 60
    return {"analysis": analyze_trial(frame, spec, meta), "truth": helm.describing_function,
            "ship": ship, "frame": frame,
            "rudder_rms_deg": float(frame["rudder_deg"][after].std()),
            "helm_rms_deg": float(np.degrees(frame["helm_cmd_rad"][after].std()))}


def simulate_many(name, ship_name, duration, seeds, remnant_deg, sea) -> list[dict]:
    """:func:`simulate` of every seed in ``seeds`` at once (module docstring): the same
    result dicts, without the logs on disk."""
    import pandas as pd

    from shiphandling.experiments.kinds.course.batch_run import log_columns, run_histories
    from shiphandling.experiments.kinds.course.session import COLUMNS
    from shiphandling.shipdata.ships import load_ship
    from shiphandling.specs.course import trial_disturbance

    ship = load_ship(ship_name)
    specs = [trial_spec(name, ship, duration, seed, sea) for seed in seeds]
    helms = []
    for seed in seeds:
        helms.append(operator_for(name, ship, remnant_deg, duration))
        helms[-1].reset(np.random.default_rng([seed, 77]))
    h = run_histories(specs, [trial_disturbance(s)[0] for s in specs],
                      helm=BatchedHelmsmen(helms))
    out = []
    for j, (spec, helm) in enumerate(zip(specs, helms)):
        cols = log_columns(h, j)
        frame = pd.DataFrame({c: (np.full(h.t.size, float(v)) if isinstance(v, str) and c != "event"
                                  else v) for c, v in zip(COLUMNS, cols)})
        out.append(_result(frame, spec, {"status": "complete"}, helm, ship))
    return out
