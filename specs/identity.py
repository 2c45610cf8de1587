"""Where a trial sits in a study, shared by every kind of trial spec."""

from __future__ import annotations

import re

__all__ = ["TrialIdentity", "safe_name"]


def safe_name(text: str) -> str:
    """A folder-safe version of a name (letters, digits, . _ - kept)."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("_") or "trial"


class TrialIdentity:
    """Mixin of the trial specs (fields ``participant``, ``block``, ``sequence``,
    ``trial``, ``duration_s``, ``dt``): step count, folder name and study key."""

    @property
    def n_steps(self) -> int:
        return int(round(self.duration_s / self.dt))

    @property
    def folder_name(self) -> str:
        return f"{self.sequence:02d}-{safe_name(self.block)}-{safe_name(self.trial)}"

    @property
    def key(self) -> str:
        """Unique within a study: participant / folder name."""
        return f"{safe_name(self.participant)}/{self.folder_name}"
