"""The virtual helmsmen of sim.controllers and sim.human_operators stepped together,
one per trial, with the arithmetic of each one alone.

:func:`batch_helm` takes the per-trial controllers a trial would run with (built by
their parameters; only their coefficients are read, so whether they were reset does not
matter) and a generator per trial, and returns an object
with ``command(e, r_obs) -> delta*`` over trials (heading errors e = course - heading
wrapped, indicated rates r_obs = r + i; rad, rad/s). Each family is a vectorised copy of
its scalar law, taking the scalar controller's own coefficients (gains, delay steps,
Tustin matrices, remnant filter) and drawing the remnant from each trial's generator
in the same order and chunk size, so every trial's commands equal the per-trial
controller's to the bit (tests/test_batched_trials.py):

- PD autopilot (Appendix IV, (4.1)): delta* = Kp (e - TD r_obs);
- PD helmsman: the same law after a delay of whole steps, plus the remnant;
- McRuer helmsman: the Tustin state-space form of Kp (1 + TL s)/((1 + TI s)(1 + TN s))
  on the delayed error, plus the remnant;
- human-limited helmsmen: sim.human_operators.HumanHelmsmen (already a batch).

An autopilot with a weather-adjust element, or any other controller, has no batched
form: :func:`batchable` says which do.
"""

from __future__ import annotations

import numpy as np

from .controllers import ControllerError, McRuerHelmsman, PDAutopilot, PDHelmsman
from .human_operators import HumanHelmsman, HumanHelmsmen

__all__ = ["batchable", "batch_helm"]

_CHUNK = 4096
"""Normals drawn at a time per trial: the scalar remnant's chunk (sim.controllers)."""


def batchable(op) -> bool:
    """Whether the per-trial controller ``op`` has a batched form here."""
    if type(op) is PDAutopilot:
        return op.weather_adjust is None
    return type(op) in (PDHelmsman, McRuerHelmsman, HumanHelmsman)


class _Delay:
    """A delay of whole steps per trial (0 allowed), zeros before the first value."""

    def __init__(self, steps: np.ndarray):
        self.steps = np.asarray(steps, np.int64)
        self.ring = int(self.steps.max()) + 1
        self.buf = np.zeros((self.ring, self.steps.size))
        self.cols = np.arange(self.steps.size)
        self.k = 0

    def __call__(self, x: np.ndarray) -> np.ndarray:
        self.buf[self.k % self.ring] = x
        out = self.buf[(self.k - self.steps) % self.ring, self.cols]
        self.k += 1
        return out


class _Remnant:
    """First-order filtered white noise per trial, as sim.controllers._Remnant:
    value = a value + b w, starting at rms * (first normal), then normals in chunks."""

    def __init__(self, remnants: list, rngs: list):
        self.a = np.array([m.a for m in remnants])
        self.b = np.array([m.b for m in remnants])
        self.on = [j for j, m in enumerate(remnants) if m.rms > 0]
        if self.on and (rngs is None or any(rngs[j] is None for j in self.on)):
            raise ControllerError("a helmsman with a remnant needs a random generator")
        self.rngs = rngs
        self.value = np.zeros(len(remnants))
        for j in self.on:
            self.value[j] = remnants[j].rms * float(rngs[j].standard_normal())
        self.w = np.zeros((_CHUNK, len(remnants)))
        self.i = _CHUNK

    def step(self) -> np.ndarray:
        if self.i >= _CHUNK:
            for j in self.on:
                self.w[:, j] = self.rngs[j].standard_normal(_CHUNK)
            self.i = 0
        self.value = self.a * self.value + self.b * self.w[self.i]
        self.i += 1
        return self.value


class _Autopilots:
    def __init__(self, ops, rngs):
        self.Kp = np.array([o.Kp for o in ops])
        self.TD = np.array([o.TD for o in ops])

    def command(self, e, r_obs):
        return self.Kp * (e - self.TD * r_obs)


class _PDHelmsmen(_Autopilots):
    def __init__(self, ops, rngs):
        super().__init__(ops, rngs)
        self.delay = _Delay([o._delay.n for o in ops])
        self.remnant = _Remnant([o._remnant for o in ops], rngs)

    def command(self, e, r_obs):
        return self.delay(super().command(e, r_obs)) + self.remnant.step()


class _McRuerHelmsmen:
    def __init__(self, ops, rngs):
        col = lambda f: np.array([f(o._ss) for o in ops])  # noqa: E731
        self.a11, self.a12 = col(lambda s: s[0][0][0]), col(lambda s: s[0][0][1])
        self.a21, self.a22 = col(lambda s: s[0][1][0]), col(lambda s: s[0][1][1])
        self.b1, self.b2 = col(lambda s: s[1][0]), col(lambda s: s[1][1])
        self.c1, self.c2, self.d = col(lambda s: s[2][0]), col(lambda s: s[2][1]), col(lambda s: s[3])
        self.x1, self.x2 = np.zeros(len(ops)), np.zeros(len(ops))
        self.delay = _Delay([o._delay.n for o in ops])
        self.remnant = _Remnant([o._remnant for o in ops], rngs)

    def command(self, e, r_obs):
        u = self.delay(e)
        x1, x2 = self.x1, self.x2
        y = self.c1 * x1 + self.c2 * x2 + self.d * u
        self.x1 = self.a11 * x1 + self.a12 * x2 + self.b1 * u
        self.x2 = self.a21 * x1 + self.a22 * x2 + self.b2 * u
        return y + self.remnant.step()


class _Humans:
    def __init__(self, ops, rngs):
        self.batch = HumanHelmsmen([o.law for o in ops])
        self.batch.reset(rngs)

    def command(self, e, r_obs):
        return self.batch.command(e, r_obs)


def _family(op):
    """The batched class of ``op`` and what must match for trials to share it (a human
    with a remnant adds noise every step, one without adds nothing, as alone)."""
    if type(op) is PDAutopilot:
        return _Autopilots, ()
    if type(op) is PDHelmsman:
        return _PDHelmsmen, ()
    if type(op) is McRuerHelmsman:
        return _McRuerHelmsmen, ()
    return _Humans, (op.law.remnant_rms > 0,)


class _Mixed:
    """Families side by side; each trial's command comes from its own family."""

    def __init__(self, parts, n: int):
        self.parts = parts
        self.n = n

    def command(self, e: np.ndarray, r_obs: np.ndarray) -> np.ndarray:
        if len(self.parts) == 1:
            return self.parts[0][1].command(e, r_obs)
        out = np.empty(self.n)
        for idx, part in self.parts:
            out[idx] = part.command(e[idx], r_obs[idx])
        return out


def batch_helm(operators: list, rngs: list):
    """The batched form of the per-trial controllers ``operators`` (each built for its
    ship and dt, see :func:`batchable`), started with one generator per trial as
    ``reset(rng)`` starts each alone."""
    if not operators:
        raise ControllerError("batch_helm needs at least one helmsman")
    bad = [type(op).__name__ for op in operators if not batchable(op)]
    if bad:
        raise ControllerError(f"no batched form for {sorted(set(bad))}")
    groups: dict = {}
    for j, op in enumerate(operators):
        groups.setdefault(_family(op), []).append(j)
    parts = []
    for (cls, _), idx in groups.items():
        parts.append((np.array(idx), cls([operators[j] for j in idx], [rngs[j] for j in idx])))
    return _Mixed(parts, len(operators))
