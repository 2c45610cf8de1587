"""Running a trial: the simulation core, a helm (human or model) and the log, stepped together.

:class:`TrialSession` is what both the pygame station and the headless runner
drive: ``step()`` reads the helm once, logs the sample and advances the core one
fixed dt. :func:`run_trial` is the headless loop with a virtual helmsman, with
resume semantics: a trial whose folder already holds a complete log is skipped;
an unfinished one is moved aside (``NAME.incomplete-N``, nothing recorded is lost)
and run again.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from sim.controllers import Observation, make_operator
from sim.core import Simulation
from sim.ship import DEG

from .catalogue import Catalogue
from .dp_session import DPSession, dp_commander_for
from .protocol import participant_number
from .session_base import LoggedSession
from .trial_log import (SIDECAR, TrialLogWriter, effective_status, read_sidecar,
                        software_version)
from .trial_spec import TrialSpec, trial_disturbance

__all__ = ["TrialSession", "run_trial", "operator_for", "software_version", "trial_folder",
           "is_complete", "move_aside", "session_for"]


def operator_for(spec):
    """The virtual helmsman of a course-keeping spec (``spec.operator``), reset with
    its own seeded generator (from the trial seed and the participant number); the
    automatic DP controller of a DP spec."""
    if spec.kind == "dp":
        return dp_commander_for(spec)
    params = dict(spec.operator)
    kind = params.pop("kind", "mcruer")
    if "remnant_rms_deg" in params:
        params["remnant_rms"] = params.pop("remnant_rms_deg") * DEG
    if "wa_width_deg" in params:
        params["wa_width"] = params.pop("wa_width_deg") * DEG
    op = make_operator(kind, spec.ship, spec.dt, **params)
    op.reset(np.random.default_rng([spec.seed, participant_number(spec.participant), 0x48454C4D]))
    return op


def trial_folder(study_dir: Path, spec) -> Path:
    return Path(study_dir) / spec.key


def session_for(spec, folder: Path, helm, **kwargs):
    """A TrialSession (course keeping) or DPSession (``spec.kind == 'dp'``)."""
    return (DPSession if spec.kind == "dp" else TrialSession)(spec, folder, helm, **kwargs)


class TrialSession(LoggedSession):
    """One trial in progress: core + disturbance + helm + crash-safe log.

    Parameters
    ----------
    spec : TrialSpec
    folder : Path
        The trial folder (created; see experiments.trial_log).
    helm : object with ``command(Observation) -> float`` (rad) and ``raw``
        A virtual helmsman or the UI's human helm.
    helm_info : dict
        What to record about the helm (model parameters or device).
    disturbance : array, optional
        The yaw-rate disturbance per step (rad/s); default: built from the spec.
    """

    def __init__(self, spec: TrialSpec, folder: Path, helm, helm_info: dict | None = None,
                 extra_meta: dict | None = None, disturbance: np.ndarray | None = None):
        self.spec = spec
        self.helm = helm
        if disturbance is None:
            self.disturbance, self.multisine = trial_disturbance(spec)
        else:
            self.disturbance, self.multisine = np.asarray(disturbance, float), None
        self.sim = Simulation(spec.ship, spec.dt, psi0=spec.course_at(0.0))
        self.k = 0
        meta = {
            "key": spec.key,
            "spec": spec.to_dict(),
            "helm": helm_info if helm_info is not None else getattr(helm, "params", dict)(),
            "software_version": software_version(),
            "dt": spec.dt,
            "participant": spec.participant,
            "device": spec.device,
            "multisine": self.multisine.to_dict() if self.multisine else None,
            "disturbance_rms_degps": float(np.std(self.disturbance)) / DEG,
            **(extra_meta or {}),
        }
        self.writer = TrialLogWriter(folder, meta)

    def observation(self) -> Observation:
        s = self.sim.state
        i = self.disturbance[self.k] if self.k < self.disturbance.size else 0.0
        return Observation(self.k * self.spec.dt, s.psi, self.spec.course_at(s.t),
                           s.r + i, s.delta)

    def step(self, wall_s: float = math.nan) -> Observation:
        """Read the helm, log sample k, advance the core one dt. Returns the
        observation of sample k (what the helm saw and the log holds)."""
        obs = self.observation()
        cmd = float(self.helm.command(obs))
        i = float(self.disturbance[self.k])
        self.writer.write(obs.t, obs.heading, obs.course, obs.rate, cmd, obs.rudder, i,
                          device_raw=getattr(self.helm, "raw", math.nan), wall_s=wall_s)
        self.k += 1
        self.sim.step(cmd, i)
        return obs



def is_complete(folder: Path) -> bool:
    """Whether ``folder`` holds a complete trial log."""
    folder = Path(folder)
    return (folder / SIDECAR).exists() and effective_status(folder, read_sidecar(folder)) == "complete"


def move_aside(folder: Path) -> Path:
    """Rename an unfinished trial folder to ``NAME.incomplete-N`` (kept, not deleted)."""
    n = 1
    while folder.with_name(f"{folder.name}.incomplete-{n}").exists():
        n += 1
    target = folder.with_name(f"{folder.name}.incomplete-{n}")
    folder.rename(target)
    return target


def run_trial(spec, study_dir: Path, helm=None) -> dict:
    """Run ``spec`` headless with ``helm`` (default: its virtual helmsman) into
    ``study_dir``, record it in the catalogue, and return a summary dict
    (``skipped`` True if a complete log was already there)."""
    study_dir = Path(study_dir)
    folder = trial_folder(study_dir, spec)
    if is_complete(folder):
        return {"key": spec.key, "path": str(folder), "status": "complete", "skipped": True}
    moved = str(move_aside(folder)) if folder.exists() else None
    helm = operator_for(spec) if helm is None else helm
    session = session_for(spec, folder, helm).open()
    try:
        while not session.done:
            session.step()
    except BaseException as exc:
        session.finish("aborted", error=f"{type(exc).__name__}: {exc}")
        raise
    meta = session.finish("complete")
    with Catalogue(study_dir) as cat:
        cat.record(folder, meta)
    return {"key": spec.key, "path": str(folder), "status": "complete", "skipped": False,
            "moved_aside": moved, "n_samples": meta["n_samples"]}
