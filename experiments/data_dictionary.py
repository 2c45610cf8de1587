"""The data dictionary: name, unit, type and description of every column of the trial
logs (the kinds' own column tuples: experiments.kinds.course.session.COLUMNS,
experiments.kinds.dp.session.dp_columns) and of the study table (the catalogue's
columns), as Frictionless Table Schemas.

The column names come from the code that writes them; this module only adds the words,
and for the study table the types and units (``_STUDY_TYPES``, ``_STUDY_UNITS``; the
export's added columns carry theirs in experiments.export_fields). A unit agrees with
the name's suffix (``_deg``, ``_radps``, ``_rad_s``, ...: :func:`unit_of`; tested). A column without a
description raises (tests/test_export.py checks every kind's columns), so a new column
cannot ship undocumented.
"""

from __future__ import annotations

import re

__all__ = ["UNIT_SUFFIXES", "unit_of", "describe", "field", "table_schema", "MISSING_VALUES",
           "dictionary_markdown", "study_type", "declared_unit", "study_schema", "model_schema",
           "model_columns", "MODELS_FILE"]

UNIT_SUFFIXES = (("_radps", "rad/s"), ("_degps", "deg/s"), ("_degpm", "deg/min"),
                 ("_deg", "deg"), ("_rad_s", "rad/s"), ("_s2_per_rad2", "s^2/rad^2"),
                 ("_per_s", "1/s"), ("_per_min", "1/min"), ("_rad", "rad"), ("_mps", "m/s"),
                 ("_Nm", "N m"), ("_N", "N"), ("_dB", "dB"), ("_m", "m"), ("_s", "s"),
                 ("_utc", "ISO 8601 UTC"), ("_percent", "%"))
MISSING_VALUES = ["", "nan", "NaN"]
"""How a missing number is written (Python's repr of NaN is ``nan``)."""

_SAMPLES = {
    # course keeping (experiments.kinds.course.session)
    "t_s": "time of the sample from the start of the trial; row k is the state at k dt",
    "heading_deg": "heading psi (compass), unwrapped",
    "course_deg": "ordered course",
    "heading_error_deg": "heading error e = ordered course - heading, wrapped to [-180, 180) (Fig. 2.7)",
    "yaw_rate_degps": "rate a rate-of-turn indicator shows: ship yaw rate plus the output disturbance",
    "helm_cmd_deg": "helm command delta* (commanded rudder) held over [t_k, t_k+1)",
    "rudder_deg": "actual rudder angle delta after the steering gear (AII.2)",
    "disturbance_degps": "yaw-rate disturbance i(t) added at the output (4.19)",
    "device_raw": "the helm device's raw value (key direction, joystick axis, wheel angle); empty for virtual helmsmen",
    "wall_s": "wall-clock time of the sample since the trial started, pauses included: the "
              "clock of the events' wall_s, so start_utc + wall_s is its UTC time (station only)",
    "event": "events on this row ('|'-separated tokens: pause, resume, input_*, course_change, ...)",
    "heading_rad": "heading psi, exact SI value the simulation used (replay feeds it back)",
    "helm_cmd_rad": "helm command delta*, exact SI value",
    "disturbance_radps": "yaw-rate disturbance i(t), exact SI value",
    # DP (experiments.kinds.dp.session)
    "north_m": "vessel position north of the target frame's origin (earth)",
    "east_m": "vessel position east (earth)",
    "north_offset_m": "position error north: the vessel's offset from the target",
    "east_offset_m": "position error east",
    "position_offset_m": "distance of the vessel from the target",
    "heading_offset_deg": "heading error: vessel heading minus target heading, wrapped",
    "u_mps": "surge velocity (body)",
    "v_mps": "sway velocity (body)",
    "r_degps": "yaw rate",
    "X_cmd_N": "surge force commanded to the allocator",
    "Y_cmd_N": "sway force commanded",
    "N_cmd_Nm": "yaw moment commanded",
    "X_act_N": "surge force the thrusters delivered at their actual state (28)",
    "Y_act_N": "sway force delivered",
    "N_act_Nm": "yaw moment delivered",
    "feasible": "1 when the allocator met every thruster's sector, else 0",
    "gust_mps": "wind gust u_k added to the mean wind (Davenport spectrum)",
    "current_mps": "current speed c_k",
    "input_x": "the person's surge deflection in [-1, 1] (empty for automatic DP)",
    "input_y": "the person's sway deflection in [-1, 1]",
    "input_n": "the person's yaw deflection in [-1, 1]",
}
_THRUSTER = {
    "thrust_cmd_N": "thrust the allocator commanded to thruster {i}",
    "azimuth_cmd_deg": "azimuth the allocator commanded to thruster {i}",
    "thrust_N": "actual thrust of thruster {i} (after its thrust-rate limit)",
    "azimuth_deg": "actual azimuth of thruster {i} (after its slew limit)",
    "slew_limited": "1 while thruster {i}'s azimuth lags its command by more than one step's slew",
}
_STUDY = {
    "key": "the trial folder, relative to the study folder (one row per attempt)",
    "study": "study name from the protocol", "participant": "participant id",
    "block": "protocol block", "sequence": "1-based position of the trial in the participant's session",
    "trial": "trial name from the protocol", "ship": "ship preset (course keeping) or DP vessel",
    "sea": "sea state (course keeping) or DP weather", "practice": "1 for a practice trial",
    "status": "complete, aborted, incomplete or running (trials list also: missing, unreadable)", "path": "trial folder (relative)",
    "start_utc": "when the trial started (its first step: wall_s = 0; at the station after the countdown)", "opened_utc": "when the station opened the log (before the countdown)", "end_utc": "when the trial ended",
    "n_samples": "rows in samples.csv", "kind": "trial kind (course, dp, ...)",
    "allocator": "DP thrust allocator (empty for course keeping)",
    "scores_json": "every analysis figure of the trial as JSON (the columns below are a subset)",
    "updated_utc": "when this row was last written", "trial_key": "participant/trial, the same for every attempt",
    "attempt": "attempt number (0 = the current one)", "fingerprint": "hash of the trial's spec",
    "problems": "integrity problems found in the log, if any",
    "tlx_raw": "NASA-TLX raw score (0-100), if asked", "tlx_weighted": "NASA-TLX weighted score",
    "handling_rating": "Cooper-Harper-style handling rating (1-10), if asked",
    "rms_heading_deg": "rms heading error after the run-in", "rms_rudder_deg": "rms rudder after the run-in",
    "theta_c_deg": "phase compensation angle of ship + gear (ch. 2.4.1; negative = lead needed)",
    "crossover_rad_s": "identified loop crossover frequency (2.6)",
    "phase_margin_deg": "identified phase margin at the crossover",
    "helmsman_lead_deg": "phase of the identified G_H at the crossover",
    "coherence_mean": "mean coherence of disturbance and helm command in the band",
    "rms_position_m": "DP: rms distance from the target after the run-in",
    "thrust_cost": "DP: the paper's cost J = integral of ||T_ex|| dt over the commanded thrusts "
                   "(Ioki & Kajiwara (25)), allocator units times s",
    "slew_limit_s": "DP: time at the slew limit, mean over the thrusters",
    "azimuth_reversals": "DP: times an azimuth reversed after turning at least 5 deg, summed over the thrusters",
    # what made the log (experiments.provenance; empty for logs before sidecar format 3)
    "env_python": "Python version that wrote the log", "env_numpy": "numpy version",
    "env_scipy": "scipy version", "env_pandas": "pandas version", "env_pygame": "pygame version",
    "env_control": "python-control version", "env_matplotlib": "matplotlib version",
    "env_platform": "operating system, release and machine", "env_cpu": "CPU model",
    "env_blas": "BLAS libraries loaded (threadpoolctl: API, version, CPU kernel, threads)",
    "env_openblas_coretype": "OPENBLAS_CORETYPE when set (it picks the CPU kernel)",
    "env_git_commit": "git commit of the code, when run from a checkout",
    "env_git_dirty": "True when that checkout had uncommitted changes",
}
MODELS_FILE = "participant_models.csv"
"""The participant-model table beside a study (``study predict`` writes it)."""
_MODELS = {
    "participant": "participant id",
    "predictable": "True when a model was fitted (else `reason` says why not)",
    "reason": "why the participant is not predictable (flagged nonlinear or time_varying, "
              "fewer than two ships with an identified loop)",
    "trials": "the participant's main trials", "trials_used": "trials whose loop entered the model",
    "crossover_scale": "crossover placement s: omega_c = s omega_theta_c (Figs. 2.10-2.15)",
    "crossover_scale_lo": "2.5 % bound of s for a new trial (parameter error and between-trial spread)",
    "crossover_scale_hi": "97.5 % bound of s",
    "margin_aimed_deg": "phase margin aimed at: lead = min(need + margin, largest lead) (ch. 2.3.2)",
    "margin_aimed_lo_deg": "2.5 % bound of the margin aimed at",
    "margin_aimed_hi_deg": "97.5 % bound of the margin aimed at",
    "lead_max_deg": "largest lead the person gives (ch. 2.3.2: about 30, at most 60 deg)",
    "lead_max_lo_deg": "2.5 % bound of the largest lead",
    "lead_max_hi_deg": "97.5 % bound of the largest lead (the box's top when never reached)",
    "lead_limit_observed": "True when some trial shows the person at their lead limit",
    "margin_observed": "True when some trial shows the person below their lead limit",
    "largest_lead_shown_deg": "largest lead measured in the trials used",
    "own_lag_s": "tau + TI + TN of the McRuer fits, median over trials (the delay and lags the band determines)",
    "remnant_rms_deg": "remnant rms of delta* (closed-loop residual of the McRuer fit), geometric mean over trials",
    "remnant_rms_lo_deg": "2.5 % bound of the remnant rms for a new trial (spread over trials)",
    "remnant_rms_hi_deg": "97.5 % bound of the remnant rms",
    "remnant_omega_radps": "corner of the first-order remnant, median over trials",
    "remnant_uncertain": "True when that corner lies below 1 rad/s, in the operator's band, where "
                         "the fit's residual also holds fit error (the rms may be too high)",
}
_MODEL_TYPES = {
    **dict.fromkeys(("predictable", "lead_limit_observed", "margin_observed",
                     "remnant_uncertain"), "boolean"),
    **dict.fromkeys(("trials", "trials_used"), "integer"),
    **dict.fromkeys([k for k in _MODELS if k not in ("participant", "reason", "predictable",
                     "lead_limit_observed", "margin_observed", "remnant_uncertain", "trials",
                     "trials_used")], "number"),
}
"""Types of the participant-model table (``study predict`` writes it beside the study as
``participant_models.csv``; ``export`` copies it)."""
_STUDY_TYPES = {
    **dict.fromkeys(("sequence", "attempt"), "integer"),
    **dict.fromkeys(("practice", "env_git_dirty"), "boolean"),
    **dict.fromkeys(("start_utc", "opened_utc", "end_utc", "updated_utc"), "datetime"),
    **dict.fromkeys(("n_samples", "tlx_raw", "tlx_weighted", "handling_rating", "rms_heading_deg",
                     "rms_rudder_deg", "theta_c_deg", "crossover_rad_s", "phase_margin_deg",
                     "helmsman_lead_deg", "coherence_mean", "rms_position_m", "thrust_cost",
                     "slew_limit_s", "azimuth_reversals"), "number"),
}
"""Table Schema types of the study table's columns that are not text: fixed here, never
inferred from a study's values (an all-empty column is still a number)."""
_STUDY_UNITS = {
    **dict.fromkeys(("rms_heading_deg", "rms_rudder_deg", "theta_c_deg", "phase_margin_deg",
                     "helmsman_lead_deg"), "deg"),
    "crossover_rad_s": "rad/s", "rms_position_m": "m", "slew_limit_s": "s",
    **dict.fromkeys(("start_utc", "opened_utc", "end_utc", "updated_utc"), "ISO 8601 UTC"),
}
"""The unit of each study-table column that has one (tests check it against the suffix
rule, :func:`unit_of`)."""
_THR = re.compile(r"thr(\d+)_(.+)")


def _export_field(name: str):
    from .export_fields import export_columns

    return {f.name: f for f in export_columns()}.get(name)


def unit_of(name: str) -> str:
    """The unit a column's name carries (empty when it has none)."""
    if _THR.fullmatch(name):
        name = _THR.fullmatch(name).group(2)
    for suffix, unit in UNIT_SUFFIXES:
        if name.endswith(suffix):
            return unit
    return ""


def describe(name: str) -> str:
    """The description of a log or study column (KeyError for an undocumented one)."""
    m = _THR.fullmatch(name)
    if m and m.group(2) in _THRUSTER:
        return _THRUSTER[m.group(2)].format(i=m.group(1))
    if name in _SAMPLES:
        return _SAMPLES[name]
    if name in _STUDY:
        return _STUDY[name]
    if name in _MODELS:
        return _MODELS[name]
    if _export_field(name):
        return _export_field(name).description
    raise KeyError(f"column {name!r} has no description in experiments/data_dictionary.py")


def field(name: str, type_: str) -> dict:
    """One Table Schema field: name, type, unit (a custom property) and description."""
    out = {"name": name, "type": type_, "description": describe(name)}
    unit = unit_of(name)
    if unit:
        out["unit"] = unit
    return out


def table_schema(columns, types: dict[str, str] | None = None) -> dict:
    """A Frictionless Table Schema for ``columns`` (numbers unless ``types`` says)."""
    types = types or {}
    return {"fields": [field(c, types.get(c, "number")) for c in columns],
            "missingValues": MISSING_VALUES}


def sample_types(columns) -> dict[str, str]:
    return {c: "string" for c in columns if c == "event"}


def study_type(name: str) -> str:
    """The Table Schema type of a study-table or export column (KeyError for a column
    with no description)."""
    describe(name)
    f = _export_field(name)
    return f.type if f else _STUDY_TYPES.get(name, "string")


def declared_unit(name: str) -> str:
    """The unit the column tables give a study-table or export column ('' for none)."""
    f = _export_field(name)
    return f.unit if f else _STUDY_UNITS.get(name, "")


def model_schema(columns) -> dict:
    """The Table Schema of the participant-model table."""
    return table_schema(columns, {c: _MODEL_TYPES.get(c, "string") for c in columns})


def model_columns() -> list[str]:
    return list(_MODELS)


def study_schema(columns) -> dict:
    """The Table Schema of the study table (or its export): types and units as the
    column tables fix them."""
    fields = []
    for c in columns:
        out = {"name": c, "type": study_type(c), "description": describe(c)}
        if declared_unit(c):
            out["unit"] = declared_unit(c)
        fields.append(out)
    return {"fields": fields, "missingValues": MISSING_VALUES}


def _md_rows(names) -> list[str]:
    return [f"| `{n}` | {unit_of(n) or '-'} | {describe(n).replace('|', chr(92) + '|')} |"
            for n in names]


def dictionary_markdown() -> str:
    """The data dictionary as a Markdown page (the docs build writes it as
    ``reference/data-dictionary.md``): every log column and every study-table column,
    with the unit its name carries and its description."""
    from .export_fields import export_columns

    head = ["| column | unit | description |", "| --- | --- | --- |"]
    typed_head = ["| column | type | unit | description |", "| --- | --- | --- | --- |"]
    thr = [f"thr1_{k}" for k in _THRUSTER]
    return "\n".join([
        "# Data dictionary", "",
        "Generated from `experiments/data_dictionary.py` when the documentation is built. "
        "Units come from the column name's suffix: "
        + ", ".join(f"`{s}` {u}" for s, u in UNIT_SUFFIXES) + ". "
        "A missing number is written as an empty field or `nan`.", "",
        "## Trial logs (`samples.csv`)", "",
        "Course-keeping and DP logs share `t_s`, `event` and `wall_s`; each kind's columns are "
        "listed in its sidecar's `columns`.", "", *head, *_md_rows(_SAMPLES), "",
        "DP logs have one group of columns per thruster, `thr<i>_...` (shown for thruster 1):",
        "", *head, *_md_rows(thr), "",
        "## Study table (`trials.csv`, the catalogue, the export)", "",
        *typed_head, *_typed_rows(_STUDY), "",
        "## Added by `export` (every figure of the trial's analysis)", "",
        "Flattened from each trial's analysis JSON (`experiments/export_fields.py`), after the "
        "catalogue's columns and before the `env_*` columns. Types are fixed, never inferred: "
        "a number absent from every trial of a study is still a number (NaN). A DP trial "
        "has no quality flags: its `flags` and `flag_*` are empty.", "",
        *typed_head, *_typed_rows(f.name for f in export_columns()), "",
        "## Participant models (`participant_models.csv`)", "",
        "Written beside the study by `study predict` (docs/prediction.md) and copied by "
        "`export`: one row per participant.", "",
        "| column | type | unit | description |", "| --- | --- | --- | --- |",
        *[f"| `{n}` | {_MODEL_TYPES.get(n, 'string')} | {unit_of(n) or '-'} | "
          f"{describe(n).replace('|', chr(92) + '|')} |" for n in _MODELS], ""])


def _typed_rows(names) -> list[str]:
    return [f"| `{n}` | {study_type(n)} | {declared_unit(n) or '-'} | "
            f"{describe(n).replace('|', chr(92) + '|')} |" for n in names]
