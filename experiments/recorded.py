"""Recorded inputs for replay: the log's input columns as arrays, and a helm that plays
them back one step at a time (for any kind of trial)."""

from __future__ import annotations

import numpy as np

from .trial_log import TrialLog, TrialLogError

__all__ = ["Recorded", "recorded_inputs"]


class Recorded:
    """A helm that plays back recorded commands, one row per step: a float for a
    one-column series, else an array row. ``raw`` replays the device's raw values
    (a float, or a tuple per row) when they are given."""

    def __init__(self, commands: np.ndarray, raw: np.ndarray | None = None):
        self.commands = np.asarray(commands, float)
        self.raw_values = raw
        self.k = 0
        self.raw = None if self.commands.ndim > 1 else float("nan")

    def command(self, obs):
        row = self.commands[self.k]
        if self.raw_values is not None:
            r = self.raw_values[self.k]
            self.raw = float(r) if np.ndim(r) == 0 else tuple(r)
        self.k += 1
        return float(row) if self.commands.ndim == 1 else row

    def params(self) -> dict:
        return {"kind": "recorded"}


def recorded_inputs(log: TrialLog, names) -> np.ndarray:
    """The columns ``names`` of a log as an (n, len(names)) array; TrialLogError naming
    the line if any is not a number (such a log cannot be replayed)."""
    arr = log.frame[list(names)].to_numpy(float)
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        raise TrialLogError(f"{log.folder}: line {int(np.flatnonzero(bad)[0]) + 2}: "
                            f"{' or '.join(names)} is not a number; cannot replay")
    return arr
