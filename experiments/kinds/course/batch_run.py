"""Course-keeping trials with virtual helmsmen run together on the batched core.

The per-trial path (experiments.kinds.course.session) steps one Simulation and one
controller per trial and logs a row per step. Here the same trials (same dt and
length) share one sim.core.BatchSimulation and one batched helm (sim.batch_helmsmen):
at step k every trial sees the observation of its sample k - heading, ordered course
(TrialSpec.course_series), error wrapped as sim.units.wrap_angle does, indicated rate
r + i - its helmsman commands delta*, and the core advances with the same inputs. The
arithmetic is the per-trial path's operation for operation, so each trial's columns
are those its own session would log, to the bit (tests/test_batched_trials.py).

:func:`run_histories` keeps every step's values for the logs (one formatted write per
trial, experiments.trial_log.TrialLogWriter.write_block); :func:`run_scores` keeps only
running sums after the run-in, for sweeps that need scores and no samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shiphandling.sim.batch_helmsmen import batch_helm
from shiphandling.sim.core import BatchSimulation
from shiphandling.sim.human_operators import wrap_errors

__all__ = ["batch_key", "run_histories", "run_scores", "log_columns", "SCORE_FIELDS"]

_D = 180.0 / math.pi

SCORE_FIELDS = ("rms_heading_deg", "rms_rudder_deg", "rms_helm_deg", "rms_yaw_rate_degps",
                "time_outside_tolerance_s", "fraction_outside_tolerance", "tolerance_deg",
                "analysed_s")
"""What :func:`run_scores` gives per trial: the course-keeping scores ``analyze`` reports
(analysis.helmsman.scores), without rudder reversals (a loop over samples)."""


def batch_key(spec):
    """(dt, n_steps) when ``spec``'s virtual helmsman has a batched form, else None."""
    op = spec.operator
    if op.kind == "autopilot" and op.weather_adjust:
        return None
    if op.kind not in ("autopilot", "pd", "mcruer", "human"):
        return None
    return (spec.dt, spec.n_steps)


def _helm(specs, operators, rngs):
    """The batched helm of the trials' controllers (built from the specs where None);
    sim.batch_helmsmen.batch_helm refuses one without a batched form."""
    return batch_helm([spec.operator.build(spec.ship, spec.dt) if op is None else op
                       for spec, op in zip(specs, operators)], rngs)


def _steps(specs, disturbances, operators, rngs, helm=None):
    """Yield (k, psi, course, e, rate, cmd, delta, i) for every step: arrays over trials."""
    dt, n_steps = specs[0].dt, specs[0].n_steps
    if any((s.dt, s.n_steps) != (dt, n_steps) for s in specs):
        raise ValueError("trials run together must share dt and length")
    if helm is None:
        helm = _helm(specs, operators, rngs)
    rows = np.ascontiguousarray(np.stack([np.asarray(d, float)[:n_steps] for d in disturbances],
                                         axis=1))
    t = np.arange(n_steps) * dt
    courses = np.ascontiguousarray(np.stack([s.course_series(t) for s in specs], axis=1))
    sim = BatchSimulation([s.ship for s in specs], dt=dt,
                          psi0=np.array([s.course_at(0.0) for s in specs]))
    for k in range(n_steps):
        st = sim.state
        i = rows[k]
        e = wrap_errors(courses[k], st.psi)
        rate = st.r + i
        cmd = helm.command(e, rate)
        yield k, st.psi, courses[k], e, rate, cmd, st.delta, i
        sim.step(cmd, i)


@dataclass
class Histories:
    """(n_steps, trials) arrays of what each trial's log holds (SI)."""

    t: np.ndarray
    psi: np.ndarray
    course: np.ndarray
    error: np.ndarray
    rate: np.ndarray
    cmd: np.ndarray
    delta: np.ndarray
    disturbance: np.ndarray


def run_histories(specs, disturbances, operators=None, rngs=None, helm=None) -> Histories:
    """Run ``specs`` together; ``disturbances`` are their yaw-rate series (rad/s),
    ``operators`` their per-trial controllers (None: built from the specs) and ``rngs``
    their helmsman generators; or ``helm``, a batched helm of the caller's own
    (``command(errors, indicated rates) -> delta*``, arrays over the trials), which
    replaces the specs' operators (test operators with a known describing function)."""
    n, n_steps = len(specs), specs[0].n_steps
    operators = operators or [None] * n
    arrays = [np.empty((n_steps, n)) for _ in range(7)]
    for k, *values in _steps(specs, disturbances, operators, rngs, helm):
        for a, v in zip(arrays, values):
            a[k] = v
    return Histories(np.arange(n_steps) * specs[0].dt, *arrays)


def log_columns(h: Histories, j: int, device_raw: float = math.nan, t=None) -> list:
    """Trial ``j``'s columns in :data:`COLUMNS` order, as course_row forms them (degrees from
    the SI values by the same products); constant columns as strings; ``t`` the time
    column already formatted (experiments.trial_log.float_strings), shared by a group."""
    psi, course, e, rate = h.psi[:, j], h.course[:, j], h.error[:, j], h.rate[:, j]
    cmd, delta, i = h.cmd[:, j], h.delta[:, j], h.disturbance[:, j]
    return [h.t if t is None else t, psi * _D, course * _D, e * _D, rate * _D, cmd * _D, delta * _D, i * _D,
            repr(float(device_raw)), "nan", "", psi, cmd, i]


def run_scores(specs, disturbances, rngs=None, tolerance_deg: float = 2.0) -> list[dict]:
    """Run ``specs`` together and return each trial's :data:`SCORE_FIELDS` over the part
    after its run-in (as analyze takes it: t >= run_in - 1e-9), from running sums."""
    n = len(specs)
    run_in = np.array([s.run_in_s for s in specs])
    sums = np.zeros((4, n))
    outside, count = np.zeros(n), np.zeros(n)
    dt = specs[0].dt
    for k, _psi, _course, e, rate, cmd, delta, _i in _steps(specs, disturbances, [None] * n,
                                                             rngs):
        on = (k * dt >= run_in - 1e-9)
        every = on.all()
        if not (every or on.any()):
            continue
        e_deg = e * _D
        off_course = np.abs(e_deg) > tolerance_deg
        outside += off_course if every else on & off_course
        for row, x in zip(sums, (e_deg, delta * _D, cmd * _D, rate * _D)):
            x *= x                                      # fresh arrays: squared in place
            row += x if every else np.where(on, x, 0.0)
        count += on
    out = []
    for j in range(n):
        c = count[j]
        rms = np.sqrt(sums[:, j] / c) if c else np.full(4, math.nan)
        out.append(dict(zip(SCORE_FIELDS, (*map(float, rms), float(outside[j] * dt),
                                           float(outside[j] / c) if c else math.nan,
                                           float(tolerance_deg), float(c * dt)))))
    return out
