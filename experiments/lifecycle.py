"""The one trial life cycle, for every kind of trial, used by the headless runner and
the pygame station alike:

1. **claim** - take the trial's lock (experiments.locks; a trial another live process
   is writing is left alone: :class:`LockBusy`), then decide from the folder: no log
   -> run; a complete log with the same fingerprint -> skip (and re-index it if its
   catalogue row is missing or stale); a complete log with another fingerprint ->
   refuse (:class:`SpecChanged`) unless ``rerun_changed``, which moves it aside as
   ``.superseded-N``; an unfinished log -> move it aside as ``.incomplete-N`` (nothing
   recorded is lost) and run again; a folder recorded for another participant id ->
   refuse;
2. **open** - the kind's session with its log, indexed as ``running``;
3. **step** - the caller steps the session (a loop here, the frame loop at the
   station), with pause, abort and events in between;
4. **finish** - the log is finalised (complete or aborted), indexed, and the lock
   released.

The catalogue is only an index: when it cannot be written (damaged, disk full) the
trial goes on, the problem is kept in ``warnings``, and ``trials reindex`` repairs it
from the logs later. The steps are sequenced for one trial by
experiments.trial_run.TrialRun, which every runner uses (``run_trial``: steps 1-4
headless with the spec's virtual operator).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from shiphandling.sim.ship import ShipParams, with_recorded_speeds
from shiphandling.specs.identity import trial_folder

from . import kinds
from .attempts import attempts_of, next_attempt_folder
from .catalogue import Catalogue, CatalogueError
from .locks import LockBusy, TrialLock
from .notes import notes_path
from .trial_log import (
    SIDECAR,
    TrialLogError,
    effective_status,
    read_sidecar,
    software_version,
    utc_now,
    write_json_atomic,
    writer_may_live,
)

__all__ = ["trial_folder", "is_complete", "TrialLifecycle", "Claim",
           "virtual_operator", "spec_fingerprint", "SpecChanged", "LockBusy"]


class SpecChanged(ValueError):
    """A complete log was made from another spec than the one given (message names both)."""


def is_complete(folder: Path) -> bool:
    """Whether ``folder`` holds a complete trial log."""
    folder = Path(folder)
    return (folder / SIDECAR).exists() and effective_status(folder, read_sidecar(folder)) == "complete"


def virtual_operator(spec):
    """The headless operator of ``spec`` (its kind's), reset with its seeded generator."""
    return kinds.kind_of(spec).virtual_operator(spec)


def spec_fingerprint(spec, version: str | None = None) -> str:
    """The fingerprint of a typed spec (specs.identity.fingerprint)."""
    from shiphandling.specs.identity import fingerprint

    return fingerprint(spec.to_dict(), software_version() if version is None else version)


def _changes(old: dict, new: dict) -> str:
    keys = [k for k in sorted(set(old) | set(new)) if old.get(k) != new.get(k)]
    shown = []
    for k in keys[:4]:
        a, b = old.get(k), new.get(k)
        simple = lambda v: isinstance(v, (int, float, str, bool, type(None)))  # noqa: E731
        shown.append(f"{k} {a!r} -> {b!r}" if simple(a) and simple(b) else k)
    return ", ".join(shown) + (" ..." if len(keys) > 4 else "")


def _as_written_now(recorded, spec):
    """A recorded course-keeping spec whose ship predates ``V_disturbance``, as it would
    be written now (sim.ship.with_recorded_speeds: the same physics), so that a study
    begun before that change resumes without redoing its complete trials."""
    ship, now = getattr(recorded, "ship", None), getattr(spec, "ship", None)
    if isinstance(ship, ShipParams) and isinstance(now, ShipParams):
        return recorded.with_ship(with_recorded_speeds(ship, now))
    return recorded


@dataclass
class Claim:
    """A trial claimed by this process: its lock (held until finish), its folder, what
    was decided and what was moved aside."""

    spec: object
    folder: Path
    lock: TrialLock | None
    skip: bool = False
    reason: str = ""
    moved_aside: str | None = None
    fingerprint: str = ""

    def release(self) -> None:
        if self.lock is not None:
            self.lock.release()
            self.lock = None


@dataclass
class TrialLifecycle:
    """The life cycle of the trials of one study folder (module docstring).

    ``rerun_changed`` moves a complete log of another spec aside and runs the new one;
    ``wait_s`` waits that long for a trial another process is writing.
    """

    study_dir: Path
    rerun_changed: bool = False
    wait_s: float = 0.0
    warnings: list[str] = field(default_factory=list)

    def __post_init__(self):
        self.study_dir = Path(self.study_dir)

    def folder(self, spec) -> Path:
        return trial_folder(self.study_dir, spec)

    # --------------------------------------------------------------- index
    def _index(self, folder: Path, meta: dict | None = None, clear_scores: bool = False) -> None:
        try:
            with Catalogue(self.study_dir) as cat:
                cat.record(folder, meta, clear_scores=clear_scores)
        except (CatalogueError, OSError) as exc:
            self.warnings.append(f"{folder}: not indexed: {exc}")

    def _index_if_stale(self, folder: Path, meta: dict) -> None:
        try:
            with Catalogue(self.study_dir) as cat:
                if not cat.is_current(folder, meta):
                    cat.record(folder, meta)
        except (CatalogueError, OSError) as exc:
            self.warnings.append(f"{folder}: not indexed: {exc}")

    # ------------------------------------------------------------ 1. claim
    def peek(self, spec) -> str:
        """What :meth:`claim` would decide, without the lock: ``skip``, ``changed``,
        ``busy``, ``rerun`` (an unfinished attempt is there) or ``run`` (for the
        station's between-trial screens)."""
        folder = self.folder(spec)
        try:
            meta = read_sidecar(folder)
        except TrialLogError:
            return "rerun" if folder.exists() else "run"
        status = effective_status(folder, meta)
        if status == "running":
            return "busy"
        if status != "complete":
            return "rerun"
        return "skip" if self._same_spec(meta, spec) else "changed"

    def previous(self, spec) -> dict | None:
        """The sidecar of ``spec``'s unfinished earlier attempt (status, events, seed),
        or None."""
        try:
            return read_sidecar(self.folder(spec))
        except TrialLogError:
            return None

    def amend(self, folder: Path, **fields) -> dict:
        """Add ``fields`` to a finished trial's sidecar (questionnaire answers), under
        its lock, and re-index it; the samples are not touched."""
        with TrialLock(folder, wait_s=5.0):
            meta = read_sidecar(folder)
            meta.update(fields)
            write_json_atomic(Path(folder) / SIDECAR, meta)
        self._index(Path(folder), meta)
        return meta

    def _same_spec(self, meta: dict, spec) -> bool:
        try:
            recorded = _as_written_now(kinds.spec_from_meta(meta), spec)
        except (ValueError, KeyError, TypeError):
            return False
        version = meta.get("software_version", "unknown")
        return spec_fingerprint(recorded, version) == spec_fingerprint(spec)

    def claim(self, spec) -> Claim:
        """Step 1 (module docstring): the lock and the decision. Raises LockBusy or
        SpecChanged; a ``skip`` claim holds no lock."""
        folder = self.folder(spec)
        lock = TrialLock(folder, self.wait_s).acquire()
        try:
            self._index_attempts(folder)
            return self._decide(spec, folder, lock)
        except BaseException:
            lock.release()
            raise

    def _decide(self, spec, folder: Path, lock: TrialLock) -> Claim:
        fp = spec_fingerprint(spec)
        if not folder.exists():
            return Claim(spec, folder, lock, fingerprint=fp)
        try:
            meta = read_sidecar(folder)
        except TrialLogError:
            meta = None
        if meta is not None and meta.get("participant", spec.participant) != spec.participant:
            raise SpecChanged(f"{folder} belongs to participant {meta.get('participant')!r}, "
                              f"not {spec.participant!r} (the file system folded their ids "
                              "together); use another study folder or id")
        if meta is not None and meta.get("status") == "running":
            alive = writer_may_live(folder, meta)
            if alive:                    # we hold a lock, but not the one it holds
                raise LockBusy(f"{folder} says running and {alive}: it is left alone "
                               "(was its lock file deleted?)")
        if meta is not None and effective_status(folder, meta) == "complete":
            if self._same_spec(meta, spec):
                lock.release()
                self._index_if_stale(folder, meta)
                return Claim(spec, folder, None, skip=True, reason="already complete",
                             fingerprint=fp)
            if not self.rerun_changed:
                raise SpecChanged(self._changed_message(folder, meta, spec, fp))
            moved = self._move_aside(folder, meta, "superseded")
            return Claim(spec, folder, lock, moved_aside=moved, fingerprint=fp)
        moved = self._move_aside(folder, meta, "incomplete")
        return Claim(spec, folder, lock, moved_aside=moved, fingerprint=fp)

    def _changed_message(self, folder: Path, meta: dict, spec, fp: str) -> str:
        try:
            old = kinds.spec_from_meta(meta).to_dict()
            what = _changes(old, spec.to_dict())
        except (ValueError, KeyError, TypeError):
            what = "the recorded spec cannot be read"
        old_fp = meta.get("fingerprint") or "none recorded"
        version = meta.get("software_version", "unknown")
        now = software_version()
        if version != now:
            what = (what + "; " if what else "") + f"software {version} -> {now}"
        return (f"{folder}: the complete log there was made from another trial spec "
                f"(fingerprint {old_fp[:12]}) than the one given now ({fp[:12]}): {what}. "
                "Use --rerun-changed to keep the old log as a superseded attempt and run the "
                "new spec, or another --out")

    def _index_attempts(self, folder: Path) -> None:
        """Index the trial's earlier attempts whose rows are missing or stale: a kill
        between moving one aside and indexing it left it out (attempts are made only
        under the trial's lock, which the caller holds)."""
        for attempt in attempts_of(folder):
            try:
                meta = read_sidecar(attempt)
            except TrialLogError:
                continue                     # no readable sidecar: not a trial folder
            self._index_if_stale(attempt, meta)

    def _move_aside(self, folder: Path, meta: dict | None, why: str) -> str:
        """Rename an earlier attempt beside the trial (experiments.attempts) and index it;
        a sidecar still saying ``running`` (its writer is dead: we hold the lock) says
        ``incomplete`` from now on."""
        if meta is not None and meta.get("status") == "running":
            meta = dict(meta, status="incomplete", moved_aside_utc=utc_now())
            write_json_atomic(folder / SIDECAR, meta)
        target = next_attempt_folder(folder, why)
        folder.rename(target)
        notes = notes_path(folder)
        if notes.exists():                # the experimenter's notes go with their attempt
            notes.rename(notes_path(target))
        if meta is not None:
            self._index(target, meta)
        return str(target)

    # ------------------------------------------------------------- 2. open
    def open(self, claim: Claim, helm, helm_info: dict | None = None,
             extra_meta: dict | None = None, background: bool = False, index: bool = True,
             inputs=None):
        """Step 2: the kind's session of a claimed trial, its log open, indexed running
        (``background``: its writer writes and fsyncs from a thread of its own;
        ``index=False`` leaves the indexing to :meth:`index_running`; ``inputs``: the
        kind's input series instead of the spec's, e.g. an imported log's disturbance)."""
        spec = claim.spec
        extra = {"fingerprint": claim.fingerprint, **(extra_meta or {})}
        if claim.moved_aside:
            extra["previous_attempt"] = Path(claim.moved_aside).name
        session = kinds.kind_of(spec).session(spec, claim.folder, helm, helm_info, extra,
                                              inputs)
        if session.writer is not None:
            session.writer.background = background
        try:
            session.open()
            if index:
                self.index_running(session)
        except BaseException as exc:     # a SIGTERM while the log was being opened or indexed
            self._abort_opening(session, exc)
            raise
        return session

    def _abort_opening(self, session, exc: BaseException) -> None:
        """End a trial interrupted while its log was being opened (its header or sidecar
        already written) or indexed as ``aborted``, not left ``running``."""
        writer = session.writer
        if writer is None or not writer.started or writer.closed:
            return
        session.finish("aborted", error=f"{type(exc).__name__}: {exc}")
        self._index(session.folder, writer.meta)

    def index_running(self, session) -> None:
        """Index a just-opened trial as ``running`` (a new attempt: old scores cleared),
        from the writer's own sidecar, which carries the status (the session's copy
        does not)."""
        meta = session.writer.meta if session.writer is not None else session.meta
        self._index(session.folder, meta, clear_scores=True)

    # ----------------------------------------------------------- 4. finish
    def finish(self, claim: Claim, session, status: str, **extra) -> dict:
        """Step 4: finalise the log, index it, release the lock; returns the sidecar."""
        try:
            meta = session.finish(status, **extra)
            # scores stored while it ran (an analysis racing a resume) were of a partial log
            self._index(session.folder, meta, clear_scores=True)
            return meta
        finally:
            claim.release()
