"""What every kind of trial session shares: a step counter over a spec, and the
crash-safe log writer it fills (runner.TrialSession, dp_session.DPSession)."""

from __future__ import annotations

from pathlib import Path

from .trial_log import TrialLogWriter

__all__ = ["LoggedSession"]


class LoggedSession:
    """Base of the trial sessions: subclasses set ``spec``, ``k`` and ``writer``
    and implement ``observation()`` and ``step(wall_s)``, which logs sample k and
    returns its observation."""

    spec = None
    k: int = 0
    writer: TrialLogWriter

    @property
    def folder(self) -> Path:
        return self.writer.folder

    @property
    def done(self) -> bool:
        return self.k >= self.spec.n_steps

    @property
    def time_left_s(self) -> float:
        return max(0.0, (self.spec.n_steps - self.k) * self.spec.dt)

    def open(self):
        """Create the trial folder and write the sidecar and CSV header."""
        self.writer.open()
        return self

    def event(self, token: str) -> None:
        self.writer.event(token)

    def finish(self, status: str = "complete", **extra) -> dict:
        return self.writer.close(status, **extra)
