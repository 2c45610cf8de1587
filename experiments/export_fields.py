"""The export's columns beyond the catalogue's (issue 33 item 2): every figure a trial's
analysis adds (its ``scores_json``, analysis.helmsman.trial.TrialAnalysis.to_dict and the
DP kind's scores), the quality flags as a list and one boolean each, and the ship's or
vessel's numbers from the sidecar's spec.

One table, :data:`EXPORT_FIELDS`, names each column with its Table Schema type, its unit,
where it comes from and what it means: the flattening (:func:`flat_fields`) and the data
dictionary (experiments.data_dictionary) both read it, so a column cannot be exported
without its type, unit and words. Types are fixed here, never inferred from the values, so
that two studies give a column the same type (a number absent from every trial is still a
number: NaN).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from shiphandling.analysis.helmsman.flags import QUALITY_FLAGS

__all__ = ["ExportField", "EXPORT_FIELDS", "FLAG_FIELDS", "flat_fields", "export_columns"]


@dataclass(frozen=True)
class ExportField:
    """A column: ``source`` is ``"scores"`` (the analysis JSON) or ``"spec"`` (the
    sidecar's spec), ``path`` the keys (and list indices) to the value there."""

    name: str
    type: str
    unit: str
    source: str
    path: tuple
    description: str


def _s(name, type_, unit, path, description) -> ExportField:
    return ExportField(name, type_, unit, "scores", tuple(path), description)


def _ship(name, unit, key, description) -> ExportField:
    return ExportField(name, "number", unit, "spec", ("ship", key), description)


def _interval(name: str, unit_suffix: str, unit: str, key: str, what: str) -> list[ExportField]:
    return [_s(f"{name}_ci_{end}{unit_suffix}", "number", unit, (key, i),
               f"{'lower' if i == 0 else 'upper'} end of the confidence interval of the {what}")
            for i, end in enumerate(("low", "high"))]


def _mcruer(param: str, suffix: str, unit: str, what: str) -> list[ExportField]:
    return [_s(f"mcruer_{param}{suffix}", "number", unit, ("mcruer_fit", "params", param),
               f"{what} of the fitted McRuer operator Kp (1 + TL s) e^(-tau s) / ((1 + TI s)"
               "(1 + TN s)) (ch. 2.3.2)"),
            _s(f"mcruer_{param}_std{suffix}", "number", unit, ("mcruer_fit", "std", param),
               f"standard error of mcruer_{param}{suffix} (Jacobian at the optimum; 0 when fixed)")]


def _fit_sum(key: str, what: str) -> list[ExportField]:
    """A sum of the McRuer fit's time constants (s) and its standard error."""
    return [_s(f"mcruer_{key}_s", "number", "s", ("mcruer_fit", f"{key}_s"), what),
            _s(f"mcruer_{key}_std_s", "number", "s", ("mcruer_fit", f"{key}_std_s"),
               f"standard error of mcruer_{key}_s")]


EXPORT_FIELDS: tuple[ExportField, ...] = (
    # the loop (course keeping; analysis.helmsman.trial)
    _s("L_over_V_s", "number", "s", ("L_over_V",), "ship length over speed, L/V"),
    _s("omega_theta_c_rad_s", "number", "rad/s", ("omega_theta_c",),
       "frequency of the ship + gear's least phase lag, where theta_c is read (ch. 2.4.1)"),
    _s("required_lead_at_crossover_deg", "number", "deg", ("required_lead_at_crossover_deg",),
       "lead the helmsman must supply at the identified crossover for a zero margin"),
    _s("crossover_at_min_lead", "boolean", "", ("crossover_at_min_lead",),
       "the crossover lies where the ship needs least lead (true by the crossover model)"),
    *_interval("crossover", "_rad_s", "rad/s", "crossover_ci_rad_s", "crossover frequency"),
    *_interval("phase_margin", "_deg", "deg", "phase_margin_ci_deg", "phase margin"),
    *_interval("helmsman_lead", "_deg", "deg", "helmsman_lead_ci_deg", "helmsman's lead"),
    _s("crossover_position", "string", "", ("crossover_position",),
       "where the crossover lies in the analysed band (inside, below, above, edge)"),
    _s("crossover_resolved", "boolean", "", ("crossover_resolved",),
       "|L| around the crossover is known to +-1 dB (the local model's crossover interval "
       "times the loop's slope, else the band's bins there)"),
    _s("loop_estimator", "string", "", ("loop_estimator",),
       "where crossover, margin, lead and their intervals come from: local (the local "
       "polynomial model at the crossover) or band (the describing function's bins)"),
    _s("loop_slope", "number", "", ("loop_slope",),
       "log-log slope of |L| at the crossover (local estimate; the crossover model's is -1)"),
    _s("local_loop_crossover_rad_s", "number", "rad/s", ("local_loop", "crossover_rad_s"),
       "crossover of the local estimate (the reported one when identified)"),
    _s("local_loop_phase_margin_deg", "number", "deg", ("local_loop", "phase_margin_deg"),
       "phase margin of the local estimate (the reported one when identified)"),
    _s("local_loop_helmsman_lead_deg", "number", "deg", ("local_loop", "helmsman_lead_deg"),
       "helmsman's lead of the local estimate (the reported one when identified)"),
    _s("local_loop_slope", "number", "", ("local_loop", "loop_slope"),
       "log-log slope of |L| at the local estimate's crossing"),
    _s("local_loop_lines", "number", "", ("local_loop", "lines"),
       "DFT lines of the local model's window"),
    _s("local_loop_dof", "number", "", ("local_loop", "dof"),
       "real degrees of freedom of the local model's residual (its Student t)"),
    _s("local_loop_g_order", "number", "", ("local_loop", "g_order"),
       "order of the local G_H polynomial the reported figures come from: 2, or 3 where "
       "the cubic's difference from the quadratic passes its test"),
    _s("local_loop_identified", "boolean", "", ("local_loop", "identified"),
       "the local estimate identifies the loop (false: loop_unidentified, withheld)"),
    _s("local_loop_reason", "string", "", ("local_loop", "reason"),
       "why the local estimate does not identify the loop"),
    _s("measured_crossover_rad_s", "number", "rad/s", ("loop_as_measured", "crossover_rad_s"),
       "crossover as measured, when the reported one is withheld (see withheld)"),
    _s("measured_phase_margin_deg", "number", "deg", ("loop_as_measured", "phase_margin_deg"),
       "phase margin as measured, when the reported one is withheld"),
    _s("measured_helmsman_lead_deg", "number", "deg", ("loop_as_measured", "helmsman_lead_deg"),
       "helmsman's lead as measured, when the reported one is withheld"),
    _s("withheld", "string", "", ("withheld",),
       "loop measures withheld and why ('measure: reason', '|'-separated)"),
    _s("excluded_from_study", "string", "", ("excluded_from_study",),
       "why the study statistics leave this trial's loop measures out (empty: used)"),
    _s("remnant_share", "number", "", ("remnant_share",),
       "share of the helm command's power not linearly related to the disturbance"),
    _s("vaf", "number", "", ("vaf",), "variance of the helm command accounted for"),
    _s("needed_trial_s", "number", "s", ("needed_trial_s",),
       "trial length the loop needs to be identified, when this one is too short"),
    _s("predicted_crossover_rad_s", "number", "rad/s", ("predicted_crossover_rad_s",),
       "crossover the measured operator's fit predicts, when the band does not reach it"),
    _s("loop_width_deg", "number", "deg", ("loop_width_deg",),
       "full width of the ship's spiral loop (AII.1)"),
    # course-keeping scores beyond the catalogue's (analysis.helmsman.scores)
    _s("rms_helm_deg", "number", "deg", ("scores", "rms_helm_deg"),
       "rms helm command after the run-in"),
    _s("rms_yaw_rate_degps", "number", "deg/s", ("scores", "rms_yaw_rate_degps"),
       "rms yaw rate after the run-in"),
    _s("rudder_reversals_per_min", "number", "1/min", ("scores", "rudder_reversals_per_min"),
       "rudder reversals per minute after the run-in"),
    _s("time_outside_tolerance_s", "number", "s", ("scores", "time_outside_tolerance_s"),
       "time with the heading error beyond the tolerance"),
    _s("fraction_outside_tolerance", "number", "", ("scores", "fraction_outside_tolerance"),
       "share of the analysed time with the heading error beyond the tolerance"),
    _s("tolerance_deg", "number", "deg", ("scores", "tolerance_deg"),
       "heading-error tolerance of the time-outside score"),
    _s("analysed_s", "number", "s", ("scores", "analysed_s"), "time analysed after the run-in"),
    _s("lost_control", "boolean", "", ("scores", "lost_control"),
       "control lost: a running 60-s rms heading error over 15 deg"),
    _s("time_to_loss_s", "number", "s", ("scores", "time_to_loss_s"),
       "time from the start when control was lost"),
    _s("max_window_rms_deg", "number", "deg", ("scores", "max_window_rms_deg"),
       "largest running 60-s rms heading error"),
    # the McRuer fit (analysis.helmsman.operator_fit)
    *_mcruer("Kp", "", "", "gain Kp (rad/rad)"),
    *_mcruer("TL", "_s", "s", "lead time constant TL"),
    *_mcruer("TI", "_s", "s", "lag time constant TI"),
    *_mcruer("tau", "_s", "s", "reaction delay tau"),
    *_mcruer("TN", "_s", "s", "neuromuscular lag TN"),
    _s("mcruer_model", "string", "", ("mcruer_fit", "model"),
       "the McRuer model chosen by AIC: 'TN free' (TI and TN free), 'TN = 0' (one lag, TI), "
       "'TI = 0, TN = 0' (a pure lead) or 'TN fixed'; a lag the model leaves out reads 1e-9 s, "
       "std 0"),
    *_fit_sum("total_lag", "total lag tau + TI + TN of the fit: what the band determines, "
              "whichever of the delay and the two lags holds it"),
    _s("mcruer_at_bound", "string", "", ("mcruer_fit", "at_bound"),
       "the fitted parameters that ended on a bound of the search (' | '-separated; empty "
       "when none): their standard errors are not ones"),
    *_fit_sum("tau_effective", "effective delay tau + TN of the fit, leaving out a lag TI it "
              "finds; NaN (withheld) when tau or TN ends on a bound, where a lag TI holds the "
              "delay (read mcruer_total_lag_s)"),
    _s("mcruer_rms_log_error", "number", "", ("mcruer_fit", "rms_log_error"),
       "rms of the fit's weighted complex-log residuals"),
    _s("mcruer_success", "boolean", "", ("mcruer_fit", "success"), "the fit converged"),
    # the quality tests (analysis.helmsman.linearity, stationarity)
    _s("linearity_nonlinear_share", "number", "", ("linearity", "nonlinear_share"),
       "share of the helm's power a nonlinear model explains beyond the linear one"),
    _s("linearity_linear_misfit", "number", "", ("linearity", "linear_misfit"),
       "the linear residual's share of the helm command's variance"),
    _s("linearity_threshold", "number", "", ("linearity", "threshold"),
       "nonlinear_share above which the trial is flagged nonlinear"),
    _s("linearity_distribution_distance", "number", "", ("linearity", "distribution_distance"),
       "distance of the helm's amplitude distribution from a linear operator's"),
    _s("linearity_distance_threshold", "number", "", ("linearity", "distance_threshold"),
       "distribution distance above which the trial is flagged nonlinear"),
    _s("linearity_evidence", "string", "", ("linearity", "evidence"),
       "the tests that found the helmsman nonlinear ('|'-separated)"),
    _s("stationarity_drift_dB", "number", "dB", ("stationarity", "drift_db"),
       "mean change of the helmsman's gain from the first half of the trial to the second (+ = grew)"),
    _s("stationarity_drift_se_dB", "number", "dB", ("stationarity", "drift_se_db"),
       "standard error of stationarity_drift_dB"),
    _s("stationarity_n_bins", "number", "", ("stationarity", "n_bins"),
       "frequencies the drift is measured over"),
    _s("stationarity_z", "number", "", ("stationarity", "z"),
       "drift in standard errors above which the trial is flagged time_varying"),
    _s("stationarity_min_drift_dB", "number", "dB", ("stationarity", "min_drift_db"),
       "drift below which the trial is never flagged time_varying"),
    _s("notes", "string", "", ("notes",), "the analysis's notes (' | '-separated)"),
    _s("experimenter_notes", "string", "", ("experimenter_notes",),
       "notes the experimenter added to the trial (' | '-separated)"),
    # the estimator's settings (analysis.helmsman.describing_function)
    _s("describing_function_method", "string", "", ("describing_function_method",),
       "estimator used: welch, multitaper or fc (Fourier coefficients of the multisine)"),
    _s("band_low_rad_s", "number", "rad/s", ("band_rad_s", 0), "lowest analysed frequency"),
    _s("band_high_rad_s", "number", "rad/s", ("band_rad_s", 1), "highest analysed frequency"),
    _s("segment_s", "number", "s", ("segment_s",), "Welch segment length"),
    _s("segment_chosen_by", "string", "", ("segment_chosen_by",),
       "what set the segment (record, ship, option)"),
    _s("n_segments", "number", "", ("n_segments",), "Welch segments averaged"),
    _s("n_averages", "number", "", ("n_averages",),
       "equivalent number of independent averages (overlap counted)"),
    _s("lowest_resolvable_rad_s", "number", "rad/s", ("lowest_resolvable_rad_s",),
       "lowest frequency the segment resolves"),
    _s("confidence", "number", "", ("confidence",), "confidence level of the intervals"),
    _s("estimator_method", "string", "", ("estimator_options", "method"),
       "--method asked for (auto, welch, multitaper, fc)"),
    _s("estimator_segment_s", "number", "s", ("estimator_options", "segment_s"),
       "--segment-s asked for (NaN: automatic)"),
    _s("estimator_overlap", "number", "", ("estimator_options", "overlap"),
       "Welch segment overlap"),
    _s("estimator_window", "string", "", ("estimator_options", "window"), "Welch window"),
    _s("estimator_prewhiten", "boolean", "", ("estimator_options", "prewhiten"),
       "--prewhiten asked for"),
    _s("estimator_loop", "string", "", ("estimator_options", "loop_estimator"),
       "--loop-estimator asked for (local, band)"),
    _s("estimator_confidence", "number", "", ("estimator_options", "confidence"),
       "confidence level asked for"),
    _s("estimator_band_low_rad_s", "number", "rad/s", ("estimator_options", "band", 0),
       "lower end of the band asked for (the band used: band_low_rad_s)"),
    _s("estimator_band_high_rad_s", "number", "rad/s", ("estimator_options", "band", 1),
       "upper end of the band asked for"),
    # DP scores beyond the catalogue's (analysis.dp)
    _s("dp_commander", "string", "", ("commander",),
       "DP: who commanded the forces (auto_dp or the person's joystick)"),
    _s("max_position_m", "number", "m", ("max_position_m",),
       "DP: largest distance from the target after the run-in"),
    _s("max_heading_offset_deg", "number", "deg", ("max_heading_deg",),
       "DP: largest heading offset after the run-in"),
    _s("rms_force_error_N", "number", "N", ("rms_force_error_N",),
       "DP: rms of commanded minus delivered force (surge, sway)"),
    _s("rms_moment_error_Nm", "number", "N m", ("rms_moment_error_Nm",),
       "DP: rms of commanded minus delivered yaw moment"),
    _s("thrust_cost_actual", "number", "", ("thrust_cost_actual",),
       "DP: J over the thrusts delivered (Ioki & Kajiwara (25)), allocator units times s"),
    _s("infeasible_s", "number", "s", ("infeasible_s",),
       "DP: time the allocator could not meet every thruster's sector"),
    # the ship's numbers (the sidecar's spec; sim.ship.ShipParams, (AII.2))
    _ship("ship_K_per_s", "1/s", "K", "Nomoto gain K of the ship (AII.1)"),
    _ship("ship_T1_s", "s", "T1", "Nomoto time constant T1"),
    _ship("ship_T2_s", "s", "T2", "Nomoto time constant T2"),
    _ship("ship_T3_s", "s", "T3", "Nomoto time constant T3 (rudder lead)"),
    _ship("ship_alpha_s2_per_rad2", "s^2/rad^2", "alpha", "coefficient of the cubic yaw-rate term"),
    _ship("ship_TE_s", "s", "TE", "steering-gear time constant TE (AII.2)"),
    _ship("ship_rate_max_rad_s", "rad/s", "rate_max", "largest rudder rate"),
    _ship("ship_rudder_max_rad", "rad", "rudder_max", "largest rudder angle"),
    _ship("ship_L_m", "m", "L", "ship length"),
    _ship("ship_V_mps", "m/s", "V", "ship speed"),
    ExportField("vessel_length_m", "number", "m", "spec", ("vessel", "length_m"),
                "DP: vessel length"),
    ExportField("vessel_beam_m", "number", "m", "spec", ("vessel", "beam_m"), "DP: vessel beam"),
    ExportField("software_version", "string", "", "meta", ("software_version",),
                "shiphandling version that wrote the log"),
)

FLAG_FIELDS: tuple[ExportField, ...] = (
    _s("flags", "string", "", ("flags",), "quality flags of the analysis ('|'-separated)"),
    *(_s(f"flag_{code}", "boolean", "", ("flags",), f"flag {code}: {words}")
      for code, words in QUALITY_FLAGS.items()),
)


def export_columns() -> tuple[ExportField, ...]:
    """Every column the export adds, in its order."""
    return (*FLAG_FIELDS, *EXPORT_FIELDS)


def _at(d, path):
    for step in path:
        if isinstance(d, dict):
            d = d.get(step)
        elif isinstance(d, list) and isinstance(step, int) and step < len(d):
            d = d[step]
        else:
            return None
    return d


def _text(value) -> str | None:
    if value is None:
        return None
    if isinstance(value, dict):
        return " | ".join(f"{k}: {v}" for k, v in value.items()) or None
    if isinstance(value, list):
        parts = [v.get("text", str(v)) if isinstance(v, dict) else str(v) for v in value]
        return " | ".join(parts) or None
    return str(value)


def _value(f: ExportField, value):
    if f.type == "string":
        return _text(value)
    if f.type == "boolean":
        return None if value is None else bool(value)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return math.nan
    return float(value)


def flat_fields(scores: dict | None, spec: dict | None, meta: dict | None) -> dict:
    """The export's added columns of one trial, from its analysis JSON, its sidecar's
    spec and the sidecar. Absent figures are NaN (numbers) or None (text, booleans);
    a trial whose analysis has no quality flags (never analysed, or a DP trial) has
    ``flags`` and each ``flag_*`` None, not False."""
    sources = {"scores": scores or {}, "spec": spec or {}, "meta": meta or {}}
    out = {}
    flags = (scores or {}).get("flags")
    checked = isinstance(flags, list)
    out["flags"] = "|".join(flags) if checked else None
    for code in QUALITY_FLAGS:
        out[f"flag_{code}"] = code in flags if checked else None
    for f in EXPORT_FIELDS:
        out[f.name] = _value(f, _at(sources[f.source], f.path))
    return out
