"""Loss of control: the running rms of the heading error over ``window_s`` exceeds
``lost_deg`` anywhere after the run-in (defaults 60 s and 15 deg; docs/limits.md).
One definition for the limits study (experiments.limits.runner, over many trials at
once) and for a recorded trial's analysis (analysis.helmsman.trial)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["LossCriterion", "running_rms", "loss_of_control"]


@dataclass(frozen=True)
class LossCriterion:
    """Control is lost when the running rms of the heading error over ``window_s``
    exceeds ``lost_deg`` anywhere after the run-in."""

    lost_deg: float = 15.0
    window_s: float = 60.0

    def __post_init__(self):
        if not (math.isfinite(self.lost_deg) and self.lost_deg > 0):
            raise ValueError(f"loss threshold must be > 0 deg, got {self.lost_deg!r}")
        if not (math.isfinite(self.window_s) and self.window_s > 0):
            raise ValueError(f"loss window must be > 0 s, got {self.window_s!r}")

    def to_dict(self) -> dict:
        return {"lost_deg": self.lost_deg, "window_s": self.window_s}


def running_rms(e_deg: np.ndarray, dt: float, window_s: float) -> tuple[np.ndarray, int]:
    """The rms of ``e_deg`` (samples along axis 0, after the run-in) over every window of
    ``window_s`` (shortened to the record when longer), and the window in samples."""
    e_deg = np.asarray(e_deg, float)
    n = e_deg.shape[0]
    w = max(1, min(int(round(window_s / dt)), n))
    zero = np.zeros((1,) + e_deg.shape[1:])
    c2 = np.concatenate([zero, np.cumsum(e_deg**2, axis=0)])
    return np.sqrt(np.maximum(c2[w:] - c2[:-w], 0.0) / w), w


def loss_of_control(e_deg: np.ndarray, dt: float, criterion: LossCriterion = LossCriterion(),
                    first: int = 0):
    """``(lost, time_to_loss_s, max_window_rms_deg)`` of the heading errors ``e_deg``
    (deg, the samples after the run-in along axis 0, which starts at sample ``first``);
    arrays over the other axes, scalars for one trial. The time is that of the end of
    the first window over the threshold (nan when not lost)."""
    window, w = running_rms(e_deg, dt, criterion.window_s)
    over = window > criterion.lost_deg
    lost = over.any(axis=0)
    t_loss = np.where(lost, (first + w + np.argmax(over, axis=0)) * dt, np.nan)
    return lost, t_loss, window.max(axis=0)
