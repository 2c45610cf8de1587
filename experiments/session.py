"""What every kind of trial session shares: a step counter over a typed spec, the
sidecar it starts with, and the crash-safe log writer it fills (or none, for a replay
that only compares).

A kind's session (experiments.kinds.*) implements ``step(wall_s)``, which reads the
helm once, logs sample k and advances the physics one dt, returning the observation
of sample k; and ``view()``, a snapshot of what a station screen draws.
"""

from __future__ import annotations

from pathlib import Path

from .trial_log import TrialLogWriter, software_version

__all__ = ["LoggedSession"]


class LoggedSession:
    """Base of the trial sessions.

    Parameters
    ----------
    spec : a typed trial spec (specs.*)
    folder : Path or None
        The trial folder the log goes to; None runs without a log.
    helm : object with ``command(observation)``
        A virtual operator, a person's input device, or recorded inputs.
    helm_info : dict or None
        What the sidecar records about the helm (default: ``helm.params()``).
    extra_meta : dict or None
        More sidecar fields (the kind's own, the interface, replay provenance).
    columns : tuple of str
        The kind's log columns.
    """

    def __init__(self, spec, folder: Path | None, helm, helm_info: dict | None,
                 extra_meta: dict | None, columns: tuple[str, ...]):
        self.spec, self.helm, self.k = spec, helm, 0
        self.columns = columns
        self.listeners: list = []      # called with every logged row (NMEA output)
        self.meta = {
            "key": spec.key, "kind": spec.kind, "spec": spec.to_dict(),
            "helm": helm_info if helm_info is not None else getattr(helm, "params", dict)(),
            "software_version": software_version(), "participant": spec.participant,
            "device": spec.device, **(extra_meta or {}),
        }
        self.writer = (None if folder is None else
                       TrialLogWriter(folder, self.meta, columns=columns, dt=spec.dt))

    @property
    def folder(self) -> Path | None:
        return None if self.writer is None else self.writer.folder

    @property
    def done(self) -> bool:
        return self.k >= self.spec.n_steps

    @property
    def time_left_s(self) -> float:
        return max(0.0, (self.spec.n_steps - self.k) * self.spec.dt)

    def open(self):
        """Create the trial folder and write the sidecar and CSV header."""
        if self.writer is not None:
            self.writer.open()
        return self

    def mark_started(self, offset_s: float = 0.0) -> None:
        """The trial's time 0 is now (plus ``offset_s``, <= 0, when the caller's clock read
        it earlier): ``start_utc`` becomes that instant, so that ``start_utc + wall_s`` is
        the UTC time of any sample or event; the instant the log was opened (before a
        countdown) is kept as ``opened_utc``. Headless trials start as they open."""
        if self.writer is None:
            return
        from datetime import datetime, timedelta, timezone

        meta = self.writer.meta
        meta.setdefault("opened_utc", meta.get("start_utc"))
        start = datetime.now(timezone.utc) + timedelta(seconds=offset_s)
        meta["start_utc"] = start.isoformat(timespec="microseconds")

    def event(self, token: str, wall_s: float | None = None) -> None:
        """Log ``token`` on the next row (and in the sidecar, with ``wall_s``)."""
        if self.writer is not None:
            self.writer.event(token, wall_s)

    def _log(self, row) -> None:
        if self.writer is not None:
            self.writer.write_row(row)
        for listener in self.listeners:
            listener(row)

    def finish(self, status: str = "complete", **extra) -> dict:
        if self.writer is None:
            return dict(self.meta, status=status, n_samples=self.k)
        return self.writer.close(status, **extra)
