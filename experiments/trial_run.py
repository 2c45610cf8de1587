"""One trial's run through the life cycle (issue 30 item 2): claim -> open -> step ->
finish -> index, in one object that every runner uses.

:class:`TrialRun` sequences the steps of experiments.lifecycle.TrialLifecycle for one spec
and ends in a frozen :class:`TrialOutcome` keyed by ``spec.key``. Stepping is the
caller's: headless runs step the session in a loop (:func:`run_trial`), grouped runs step
sessions together on the batched core (experiments.grouped), the station steps from its
frame loop, an import writes the foreign rows. Whatever they do, an exception after the
log was opened ends the trial ``aborted`` (the run is a context manager), and a claim that
was not opened is released, so nothing is left ``running`` or locked.

Nothing else claims, opens or finishes a trial (tests/test_layering.py checks that the
life cycle's steps are called from this module only).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from pathlib import Path

from . import kinds
from .lifecycle import Claim, LockBusy, TrialLifecycle, virtual_operator
from .nmea import attach, pace

__all__ = ["TrialOutcome", "TrialRun", "run_trial", "failed_outcome", "ABSENT"]

class _Absent:
    __slots__ = ()

    def __repr__(self) -> str:
        return "ABSENT"


ABSENT = _Absent()
"""A field a runner's summary does not carry (left out of :meth:`TrialOutcome.to_dict`)."""


@dataclass(frozen=True)
class TrialOutcome:
    """What one trial's run came to: ``status`` complete, aborted, busy or failed;
    ``skipped`` when it was complete already or busy. Fields a runner does not report are
    :data:`ABSENT`; :meth:`to_dict` gives the summary dict the runners always printed."""

    key: str
    status: str
    path: object = ABSENT
    skipped: object = ABSENT
    moved_aside: object = ABSENT
    n_samples: object = ABSENT
    warnings: object = ABSENT
    error: object = ABSENT
    extra: tuple = field(default=())

    def to_dict(self) -> dict:
        """The summary, in the order the runners always printed it."""
        out = {}
        for name in _ORDER:
            value = getattr(self, name)
            if value is not ABSENT:
                out[name] = list(value) if name == "warnings" else value
        out.update(self.extra)
        return out

    def with_extra(self, **more) -> "TrialOutcome":
        return replace(self, extra=(*self.extra, *more.items()))


_ORDER = ("key", "path", "status", "skipped", "moved_aside", "n_samples", "warnings", "error")


def failed_outcome(spec, exc: BaseException) -> TrialOutcome:
    """The outcome of a trial that could not run, keyed by ``spec.key``."""
    return TrialOutcome(spec.key, "failed", error=f"{type(exc).__name__}: {exc}")


class TrialRun:
    """The run of one ``spec`` in ``life``'s study (module docstring).

    >>> run = TrialRun(TrialLifecycle(study), spec)
    >>> early = run.claim()            # busy, or complete already: the outcome; else None
    >>> with run:
    ...     session = run.open(helm)
    ...     while not session.done: session.step()
    ...     outcome = run.finish("complete")
    """

    def __init__(self, life: TrialLifecycle, spec):
        self.life, self.spec = life, spec
        self.folder: Path = life.folder(spec)
        self.claimed: Claim | None = None
        self.session = None
        self.meta: dict | None = None
        self.outcome: TrialOutcome | None = None

    def _base(self, status: str, **kw) -> TrialOutcome:
        return TrialOutcome(self.spec.key, status, path=str(self.folder), **kw)

    # 1. claim
    def claim(self, raise_busy: bool = False) -> TrialOutcome | None:
        """Claim the trial: None when it is to be run (locked for this run), else its
        outcome, ``busy`` (another process writes it; ``raise_busy``: LockBusy
        propagates instead) or ``complete`` and skipped. SpecChanged propagates (the
        caller decides)."""
        try:
            self.claimed = self.life.claim(self.spec)
        except LockBusy as exc:
            if raise_busy:
                raise
            self.outcome = self._base("busy", skipped=True, error=str(exc))
            return self.outcome
        if self.claimed.skip:
            self.outcome = self._base("complete", skipped=True, warnings=tuple(self.life.warnings))
            return self.outcome
        return None

    @property
    def moved_aside(self) -> str | None:
        return self.claimed.moved_aside if self.claimed is not None else None

    # 2. open
    def open(self, helm=None, helm_info: dict | None = None, extra_meta: dict | None = None,
             background: bool = False, index: bool = True, inputs=None):
        """Open the claimed trial's log (TrialLifecycle.open; ``helm`` default: the spec's
        virtual operator); a failure releases the claim."""
        try:
            self.session = self.life.open(self.claimed, virtual_operator(self.spec)
                                          if helm is None else helm, helm_info=helm_info,
                                          extra_meta=extra_meta, background=background,
                                          index=index, inputs=inputs)
        except BaseException:
            self.release()
            raise
        return self.session

    def index_running(self) -> None:
        """Index the opened trial as running (for an ``open(index=False)``)."""
        self.life.index_running(self.session)

    # 4. finish (3, stepping, is the caller's)
    def finish(self, status: str = "complete", **extra) -> TrialOutcome:
        """Finalise the log, index it and release the lock; the outcome (``complete``:
        with moved_aside, n_samples and warnings)."""
        meta = self.life.finish(self.claimed, self.session, status, **extra)
        self.outcome = self._base(status, skipped=False, moved_aside=self.moved_aside,
                                  n_samples=meta["n_samples"], warnings=tuple(self.life.warnings))
        self.meta = meta
        return self.outcome

    def abort(self, error: str) -> TrialOutcome:
        """End an opened trial ``aborted`` with ``error``."""
        self.finish("aborted", error=error)
        self.outcome = self._base("aborted", error=error)
        return self.outcome

    def release(self) -> None:
        """Give up a claim that was not opened."""
        if self.claimed is not None:
            self.claimed.release()

    def __enter__(self) -> "TrialRun":
        return self

    def __exit__(self, kind, exc, tb) -> None:
        if exc is None or self.outcome is not None:
            return
        if self.session is not None:
            self.abort(f"{type(exc).__name__}: {exc}")
        else:
            self.release()


def run_trial(spec, study_dir: Path, helm=None, rerun_changed: bool = False,
              wait_s: float = 0.0, nmea=None, speed: float = 0.0) -> dict:
    """Run ``spec`` headless with ``helm`` (default: its virtual operator) into
    ``study_dir`` through the life cycle, and return a summary dict: ``status``
    complete (``skipped`` True if it already was), or ``busy`` (another process is
    writing it) with ``error``; ``warnings`` when the catalogue could not be written.
    SpecChanged propagates (the caller decides). ``nmea`` (experiments.nmea settings)
    sends the rows as NMEA while the trial runs (``nmea`` in the summary: what was sent
    and what failed); ``speed`` > 0 paces the trial at that many times real time."""
    run = TrialRun(TrialLifecycle(study_dir, rerun_changed, wait_s), spec)
    early = run.claim()
    if early is not None:
        return early.to_dict()
    with run:
        session = run.open(helm)
        feed = attach(session, kinds.nmea_feed(spec, session.columns, nmea))
        t0 = time.monotonic()
        try:
            while not session.done:
                pace(session.k, spec.dt, speed, t0)
                session.step()
        finally:
            if feed is not None:
                feed.close()
        outcome = run.finish("complete")
    if feed is not None:
        outcome = outcome.with_extra(nmea=feed.report())
    return outcome.to_dict()
