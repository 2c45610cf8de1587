"""Analysis of one DP trial from its samples and sidecar (no file access here), and
the comparison of allocators over many trials.

Over the analysed window (t >= run-in):

- station keeping: rms and largest position offset (m) and heading offset (deg);
- force following: rms ||tau_cmd - tau_act|| in X-Y (N) and in N (N m), how far
  the rate-limited thrusters lag the allocator's commands;
- ``thrust_cost``: the paper's cost J = integral ||T_ex|| dt (Ioki & Kajiwara (25)),
  in allocator units times s (not joules), from the commanded thrusts
  (||T_ex||^2 = sum_i T_i^2); the same integral at the actual thrusts is
  ``thrust_cost_actual``;
- time at the slew limit: per thruster, and their mean (``slew_limit_s``);
- azimuth reversals: per thruster, the number of times the actual azimuth changes
  its turning direction after having turned at least ``min_swing_deg`` one way
  (hysteresis, so dithering in place is not counted);
- time the allocator could not meet the sectors (``infeasible_s``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from shiphandling.specs.dp import DPTrialSpec

from ..report.jsonsafe import json_safe

__all__ = ["DPTrialAnalysis", "analyze_dp_trial", "count_reversals", "allocator_table",
           "DP_METRICS"]

DP_METRICS = ("rms_position_m", "max_position_m", "rms_heading_deg", "max_heading_deg",
              "rms_force_error_N", "rms_moment_error_Nm", "thrust_cost", "thrust_cost_actual",
              "slew_limit_s", "azimuth_reversals", "infeasible_s")


def count_reversals(azimuth_deg, min_swing_deg: float = 5.0) -> int:
    """Turning-direction changes of an azimuth series (deg, wrapped or not) after a
    swing of at least ``min_swing_deg`` (module docstring)."""
    a = np.unwrap(np.asarray(azimuth_deg, float), period=360.0)
    if a.size < 2:
        return 0
    reversals, direction, extreme = 0, 0, a[0]     # direction 0: not yet turned a full swing
    for x in a[1:]:
        if direction and (x - extreme) * direction > 0:
            extreme = x                            # still turning the same way
        elif abs(x - extreme) >= min_swing_deg:
            reversals += direction != 0            # a turn back after a swing one way
            direction, extreme = (1 if x > extreme else -1), x
    return reversals


@dataclass
class DPTrialAnalysis:
    """One analysed DP trial; ``meta`` is the sidecar (status, commander)."""

    key: str
    spec: DPTrialSpec
    meta: dict
    frame: pd.DataFrame
    metrics: dict
    thrusters: pd.DataFrame
    notes: list[str] = field(default_factory=list)
    experimenter_notes: list[dict] = field(default_factory=list)

    kind = "dp"

    def to_dict(self, arrays: bool = False) -> dict:
        spec = self.spec
        d = {"kind": "dp", "trial": spec.trial, "key": self.key,
             "participant": spec.participant, "block": spec.block,
             "sequence": spec.sequence, "vessel": spec.vessel.name,
             "weather": spec.weather.name, "allocator": spec.allocator_label,
             "status": self.meta.get("status"),
             "commander": self.meta.get("helm", {}).get("kind"),
             **self.metrics, "thrusters": self.thrusters.to_dict(orient="records"),
             "notes": list(self.notes), "experimenter_notes": list(self.experimenter_notes)}
        return json_safe(d)


def analyze_dp_trial(frame: pd.DataFrame, spec: DPTrialSpec, meta: dict | None = None,
                     key: str = "", min_swing_deg: float = 5.0) -> DPTrialAnalysis:
    """Analyse one DP trial (module docstring); ``meta`` is its sidecar."""
    meta = meta or {}
    dt, run_in = spec.dt, spec.run_in_s
    unit = spec.vessel.force_unit_N
    names = [t.name for t in spec.layout.thrusters]
    part = frame[frame["t_s"] >= run_in - 1e-9].reset_index(drop=True)
    notes = []
    if len(part) < 20:
        notes.append(f"only {len(part)} samples after the {run_in:g} s run-in")
    col = lambda c: part[c].to_numpy(float)  # noqa: E731
    rms = lambda x: float(np.sqrt(np.mean(np.square(x)))) if x.size else float("nan")  # noqa: E731
    mx = lambda x: float(np.max(np.abs(x))) if x.size else float("nan")  # noqa: E731
    n_thr = len(names)
    thr = lambda f: np.column_stack([col(f"thr{i}_{f}") for i in range(1, n_thr + 1)])  # noqa: E731
    cmd, act = thr("thrust_cmd_N"), thr("thrust_N")
    slew = thr("slew_limited") > 0.5
    az = thr("azimuth_deg")
    f_err = np.hypot(col("X_cmd_N") - col("X_act_N"), col("Y_cmd_N") - col("Y_act_N"))
    reversals = [count_reversals(az[:, i], min_swing_deg) for i in range(n_thr)]
    per = pd.DataFrame({"thruster": names, "slew_limit_s": slew.sum(axis=0) * dt,
                        "azimuth_reversals": reversals,
                        "rms_thrust_N": np.sqrt(np.mean(act**2, axis=0)) if act.size else np.nan,
                        "azimuth_travel_deg": np.abs(np.diff(np.unwrap(az, period=360.0, axis=0),
                                                             axis=0)).sum(axis=0)})
    metrics = {
        "rms_position_m": rms(col("position_offset_m")), "max_position_m": mx(col("position_offset_m")),
        "rms_heading_deg": rms(col("heading_offset_deg")),
        "max_heading_deg": mx(col("heading_offset_deg")),
        "rms_force_error_N": rms(f_err), "rms_moment_error_Nm": rms(col("N_cmd_Nm") - col("N_act_Nm")),
        "thrust_cost": float(np.sqrt((cmd**2).sum(axis=1)).sum() * dt / unit),
        "thrust_cost_actual": float(np.sqrt((act**2).sum(axis=1)).sum() * dt / unit),
        "slew_limit_s": float(slew.sum() * dt / max(n_thr, 1)),
        "azimuth_reversals": int(sum(reversals)),
        "infeasible_s": float((col("feasible") < 0.5).sum() * dt),
        "analysed_s": float(len(part) * dt),
    }
    return DPTrialAnalysis(key, spec, meta, frame, metrics, per, notes)


def allocator_table(analyses: list[DPTrialAnalysis], practice: bool = False) -> pd.DataFrame:
    """Per allocator (and weather): number of trials and mean and standard deviation
    of every metric of :data:`DP_METRICS`; practice trials are left out unless
    ``practice``."""
    keep = [a for a in analyses if practice or not a.spec.practice]
    rows = pd.DataFrame([a.to_dict() for a in keep])
    if rows.empty:
        return rows
    grouped = rows.groupby(["allocator", "weather"])[list(DP_METRICS)]
    out = grouped.mean().add_suffix("_mean").join(grouped.std(ddof=1).add_suffix("_sd"))
    out.insert(0, "trials", rows.groupby(["allocator", "weather"]).size())
    order = [c for m in DP_METRICS for c in (f"{m}_mean", f"{m}_sd")]
    return out[["trials"] + order].reset_index()
