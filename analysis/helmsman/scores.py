"""Course-keeping scores of a trial (Figs. 2.16-2.18) and learning curves.

All scores use the analysed part of the trial (after the run-in). Degrees at this
edge: inputs are the log's degree columns.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import pandas as pd

from .loss_of_control import LossCriterion, loss_of_control

__all__ = ["Scores", "course_keeping_scores", "rudder_reversals", "learning_curves",
           "HEADING_TOLERANCE_DEG"]

HEADING_TOLERANCE_DEG = 2.0


@dataclass(frozen=True)
class Scores:
    rms_heading_deg: float
    rms_rudder_deg: float
    rms_helm_deg: float
    rms_yaw_rate_degps: float
    rudder_reversals_per_min: float
    time_outside_tolerance_s: float
    fraction_outside_tolerance: float
    tolerance_deg: float
    analysed_s: float
    lost_control: bool = False
    """The running rms of the heading error over 60 s exceeded 15 deg (as in the limits
    study: analysis.helmsman.loss_of_control)."""
    time_to_loss_s: float = float("nan")
    """Seconds from the start of the analysed part to the end of the first such window."""
    max_window_rms_deg: float = float("nan")

    def to_dict(self) -> dict:
        return asdict(self)


def rudder_reversals(rudder_deg: np.ndarray, hysteresis_deg: float = 0.5) -> int:
    """Number of reversals of the rudder's direction of motion; a reversal counts only
    once the rudder has come back more than ``hysteresis_deg`` from its last extreme.

    Only the record's turning points (and its ends) can start or end a reversal, since
    between two of them the rudder moves one way; the count runs over those (numpy finds
    them), which gives the sample-by-sample count exactly in a fraction of its time
    (tests/test_trial_analysis.py checks the two against each other)."""
    x = np.asarray(rudder_deg, float)
    if x.size < 2:
        return 0
    step = np.diff(x)
    moving = np.flatnonzero(step != 0)                 # flat stretches cannot turn
    turns = moving[:-1][np.sign(step[moving[:-1]]) != np.sign(step[moving[1:]])] + 1
    values = np.concatenate([x[:1], x[turns], x[-1:]]).tolist()
    count, direction, extreme = 0, 0, values[0]
    for v in values[1:]:
        if direction == 0:
            if abs(v - extreme) > hysteresis_deg:
                direction, extreme = (1 if v > extreme else -1), v
        elif direction * (v - extreme) > 0:
            extreme = v
        elif direction * (extreme - v) > hysteresis_deg:
            count, direction, extreme = count + 1, -direction, v
    return count


def _rms(x) -> float:
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    return float(np.sqrt(np.mean(x**2))) if x.size else float("nan")


def course_keeping_scores(frame: pd.DataFrame, dt: float,
                          tolerance_deg: float = HEADING_TOLERANCE_DEG) -> Scores:
    """rms heading error, rudder, helm, yaw rate; reversals per minute; time off course."""
    err = frame["heading_error_deg"].to_numpy()
    rud = frame["rudder_deg"].to_numpy()
    n = len(frame)
    minutes = n * dt / 60
    outside = np.abs(err) > tolerance_deg
    finite_rud = rud[np.isfinite(rud)]
    finite_err = err[np.isfinite(err)]
    lost, t_loss, worst = (loss_of_control(finite_err, dt, LossCriterion()) if finite_err.size
                           else (False, float("nan"), float("nan")))
    return Scores(
        rms_heading_deg=_rms(err),
        rms_rudder_deg=_rms(rud),
        rms_helm_deg=_rms(frame["helm_cmd_deg"].to_numpy()),
        rms_yaw_rate_degps=_rms(frame["yaw_rate_degps"].to_numpy()),
        rudder_reversals_per_min=rudder_reversals(finite_rud) / minutes if minutes else float("nan"),
        time_outside_tolerance_s=float(outside.sum() * dt),
        fraction_outside_tolerance=float(outside.mean()) if n else float("nan"),
        tolerance_deg=tolerance_deg,
        analysed_s=n * dt,
        lost_control=bool(lost),
        time_to_loss_s=float(t_loss),
        max_window_rms_deg=float(worst),
    )


def learning_curves(results: pd.DataFrame, score: str = "rms_heading_deg") -> pd.DataFrame:
    """Score against trial sequence, one column per participant (rows: sequence),
    from a table with columns participant, sequence and ``score``."""
    if results.empty:
        return pd.DataFrame()
    return results.pivot_table(index="sequence", columns="participant", values=score)
