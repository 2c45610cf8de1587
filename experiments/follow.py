"""Following a study folder while its trials are written, from another process or another
machine that sees the same folder (the live monitor, ui.monitor).

Only reads: the trial being written is the folder whose samples file changed last; its
rows are the fsynced part of ``samples.csv`` (experiments.trial_log reads a running log),
its sidecar gives the spec, the events and the status. A trial that has completed is
analysed once (its kind's analysis) and joins the study so far.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from shiphandling.analysis.helmsman.trial import AnalysisOptions

from . import kinds
from .catalogue import trial_folders
from .notes import read_notes
from .trial_log import SAMPLES, SIDECAR, TrialLogError, read_sidecar, read_trial

__all__ = ["Followed", "StudyFollower", "latest_trial"]

FRESH_S = 10.0
"""A log whose sidecar says running and whose samples changed this recently is taken as
being written, even when its writer's lock is not visible here (another machine)."""
SUMMARY_FIELDS = ("rms_heading_deg", "crossover_rad_s", "phase_margin_deg", "helmsman_lead_deg",
                  "coherence_mean", "theta_c_deg", "rms_position_m", "J_per_min")


def _changed(folder: Path) -> float:
    times = [p.stat().st_mtime for p in (folder / SAMPLES, folder / SIDECAR) if p.exists()]
    return max(times) if times else -math.inf


def latest_trial(study_dir: Path) -> Path | None:
    """The trial folder written to last (None in an empty study)."""
    folders = [f for f in trial_folders(study_dir) if ".superseded" not in f.name]
    return max(folders, key=_changed, default=None)


@dataclass
class Followed:
    """What the monitor shows of one trial at one moment."""

    folder: Path
    meta: dict
    frame: object            # pandas.DataFrame of the rows so far
    status: str
    kind: str
    duration_s: float
    run_in_s: float
    notes: list[dict] = field(default_factory=list)
    analysis: dict | None = None

    @property
    def t_s(self) -> float:
        return float(self.frame["t_s"].iloc[-1]) if len(self.frame) else 0.0

    @property
    def time_left_s(self) -> float:
        return max(0.0, self.duration_s - self.t_s)

    @property
    def key(self) -> str:
        return str(self.meta.get("key", self.folder.name))

    def running_rms(self, column: str) -> float:
        """rms of ``column`` after the run-in, over the rows so far (NaN before)."""
        f = self.frame
        if column not in f or not len(f):
            return float("nan")
        x = f.loc[f["t_s"] >= self.run_in_s - 1e-9, column].to_numpy(float)
        x = x[np.isfinite(x)]
        return float(np.sqrt(np.mean(x**2))) if x.size else float("nan")

    def events(self) -> list[tuple[float, str]]:
        """(t_s, token) of every event so far: the sidecar's and the event column's."""
        out = {(round(float(e.get("t_s", 0.0)), 3), str(e.get("token", e.get("event", ""))))
               for e in self.meta.get("events", []) if isinstance(e, dict)}
        f = self.frame
        if "event" in f and len(f):
            col = f["event"].fillna("").astype(str)
            for t, tok in zip(f.loc[col != "", "t_s"], col[col != ""]):
                for token in tok.split("|"):
                    out.add((round(float(t), 3), token))
        return sorted(out)


class StudyFollower:
    """Polls a study folder; ``poll()`` returns the trial being written (or the last one)."""

    def __init__(self, study_dir: Path):
        self.study_dir = Path(study_dir)
        self._analysed: dict[tuple[Path, float], dict] = {}
        self.error = ""

    def poll(self) -> Followed | None:
        folder = latest_trial(self.study_dir)
        if folder is None:
            self.error = f"no trials yet in {self.study_dir}"
            return None
        try:
            log = read_trial(folder)
        except (TrialLogError, OSError, ValueError) as exc:
            self.error = f"{folder.name}: {exc}"
            return None
        self.error = ""
        spec = log.meta.get("spec", {})
        status = log.status
        if status == "incomplete" and log.meta.get("status") == "running" and \
                time.time() - _changed(folder) < FRESH_S:
            status = "running"
        out = Followed(folder, log.meta, log.frame, status, _kind_name(log.meta),
                       float(spec.get("duration_s", math.nan)), float(spec.get("run_in_s", 0.0)),
                       read_notes(folder))
        if log.status == "complete":
            out.analysis = self.summary(folder, log)
        return out

    def summary(self, folder: Path, log=None) -> dict | None:
        """The analysis numbers of a complete trial (computed once per version)."""
        stamp = (folder, _changed(folder))
        if stamp not in self._analysed:
            try:
                log = log or read_trial(folder)
                spec = kinds.spec_from_meta(log.meta)
                a = kinds.kind_of(spec).analyze(log, spec, str(log.meta.get("key", "")),
                                                AnalysisOptions())
                d = a.to_dict(arrays=False)
            except Exception as exc:       # noqa: BLE001 - the monitor shows why, keeps going
                d = {"error": f"{type(exc).__name__}: {exc}"}
            d["folder"] = str(folder)
            d["key"] = str(log.meta.get("key", folder.name)) if log else folder.name
            self._analysed[stamp] = d
        return self._analysed[stamp]

    def study_so_far(self) -> list[dict]:
        """Summaries of every complete trial of the study, oldest first."""
        rows = []
        for folder in sorted(trial_folders(self.study_dir), key=_changed):
            if ".superseded" in folder.name:
                continue
            try:
                meta = read_sidecar(folder)      # the status is all that is needed here
            except (TrialLogError, OSError, ValueError):
                continue
            if meta.get("status") == "complete":
                s = self.summary(folder)
                rows.append({"key": s.get("key"), **{k: s.get(k) for k in SUMMARY_FIELDS if k in s}})
        return rows


def _kind_name(meta: dict) -> str:
    """The kind of a followed log, as the registry reads its sidecar (a kind this process
    does not know by the name the sidecar gives)."""
    try:
        return kinds.kind_of_meta(meta).name
    except kinds.UnknownKind:
        spec = meta.get("spec") if isinstance(meta.get("spec"), dict) else {}
        return str(spec.get("kind") or meta.get("kind") or kinds.DEFAULT_KIND)

