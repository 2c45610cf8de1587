"""The one trial life cycle, for every kind of trial, used by the headless runner and
the pygame station alike:

1. **decide** - a trial whose folder holds a complete log is skipped (resume);
2. **open** - an unfinished folder is moved aside (``NAME.incomplete-N``, nothing
   recorded is lost), and the kind's session is created with its log;
3. **step** - the caller steps the session (a loop here, the frame loop at the
   station), with pause, abort and events in between;
4. **finish** - the log is finalised (complete or aborted) and indexed in the study
   catalogue.

:func:`run_trial` is steps 1-4 headless with the spec's virtual operator.
"""

from __future__ import annotations

from pathlib import Path

from . import kinds
from .catalogue import Catalogue
from .trial_log import SIDECAR, effective_status, read_sidecar

__all__ = ["trial_folder", "is_complete", "move_aside", "TrialLifecycle", "run_trial",
           "virtual_operator"]


def virtual_operator(spec):
    """The headless operator of ``spec`` (its kind's), reset with its seeded generator."""
    return kinds.kind_of(spec).virtual_operator(spec)


def trial_folder(study_dir: Path, spec) -> Path:
    """Where ``spec``'s log lives in a study folder."""
    return Path(study_dir) / spec.key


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


class TrialLifecycle:
    """The life cycle of the trials of one study folder (module docstring)."""

    def __init__(self, study_dir: Path):
        self.study_dir = Path(study_dir)
        self.moved_aside: str | None = None

    def folder(self, spec) -> Path:
        return trial_folder(self.study_dir, spec)

    def is_done(self, spec) -> bool:
        """Step 1: True when ``spec``'s trial is complete already (skip it)."""
        return is_complete(self.folder(spec))

    def open(self, spec, helm, helm_info: dict | None = None, extra_meta: dict | None = None):
        """Step 2: move an unfinished attempt aside and open the kind's session."""
        folder = self.folder(spec)
        self.moved_aside = str(move_aside(folder)) if folder.exists() else None
        return kinds.kind_of(spec).session(spec, folder, helm, helm_info, extra_meta).open()

    def finish(self, session, status: str, **extra) -> dict:
        """Step 4: finalise the log and index it; returns the sidecar."""
        meta = session.finish(status, **extra)
        with Catalogue(self.study_dir) as cat:
            cat.record(session.folder, meta)
        return meta


def run_trial(spec, study_dir: Path, helm=None) -> dict:
    """Run ``spec`` headless with ``helm`` (default: its virtual operator) into
    ``study_dir``, record it in the catalogue, and return a summary dict
    (``skipped`` True if a complete log was already there)."""
    life = TrialLifecycle(study_dir)
    folder = life.folder(spec)
    if life.is_done(spec):
        return {"key": spec.key, "path": str(folder), "status": "complete", "skipped": True}
    helm = virtual_operator(spec) if helm is None else helm
    session = life.open(spec, helm)
    try:
        while not session.done:
            session.step()
    except BaseException as exc:
        life.finish(session, "aborted", error=f"{type(exc).__name__}: {exc}")
        raise
    meta = life.finish(session, "complete")
    return {"key": spec.key, "path": str(folder), "status": "complete", "skipped": False,
            "moved_aside": life.moved_aside, "n_samples": meta["n_samples"]}
