"""Analysis of one course-keeping trial from its samples and typed spec (no file
access here).

Order: scores (always), then the helmsman's describing function (2.6) (the Fourier
method for multisine trials, else Welch cross-spectra, or as chosen), loop measures
with their intervals (from the describing function's bins, then, unless fc or
``loop_estimator="band"``, from the local polynomial model at the crossover), a McRuer fit, a linearity test, and the quality flags. Whatever
cannot be estimated is explained in ``notes`` and the rest is still reported.

Flags (codes in ``flags``, each with a sentence in ``notes``): ``low_coherence``
(i - delta* coherence under ``LOW_COHERENCE`` at some frequencies), ``high_remnant``
(over half of delta* power not coherent with i), ``nonlinear`` (analysis.helmsman.
linearity), ``crossover_below_band`` / ``crossover_above_band`` /
``crossover_at_band_edge``, ``time_varying`` (analysis.helmsman.stationarity: the
gain changed between the halves of the trial), ``crossover_imprecise`` (|L| around it is not
resolved to +-1 dB: the band's bins there, or the local model's crossover interval), ``trial_too_short`` (the ship's expected crossover,
omega_theta_c, is below what the trial resolves; the note gives the trial length
needed).

Loop measures that cannot be trusted are withheld: crossover, margin and lead (and
their intervals) become NaN in ``loop``, in the JSON and in every table built from it,
with the reason in ``withheld`` and a flag, and the values as measured stay in
``loop_as_measured`` (the JSON's ``loop_as_measured``): ``nonlinear`` (the describing
function is only an equivalent linear gain: a relay helmsman's margin ranges over tens
of degrees from seed to seed), ``interval_unbounded`` (the band's extremes lose the
crossing, so no interval bounds it), ``loop_unidentified`` (the local estimate at
the crossover, analysis.helmsman.local_loop, finds |L| flat there or no crossing),
``implausible_loop`` (a margin or lead beyond
+-180 deg).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
import pandas as pd

from shiphandling.sim.disturbance import MultisineDesign
from shiphandling.sim.frequency import phase_compensation, plant_response
from shiphandling.sim.ship import ShipParams, loop_width
from shiphandling.sim.units import DEG
from shiphandling.specs.course import TrialSpec

from ..report.jsonsafe import json_safe
from .cross_spectra import CrossSpectra
from .flags import QUALITY_FLAGS
from .inclusion import INCLUDABLE_FLAGS, exclusion_reason
from .describing_function import (
    DescribingFunction,
    IdentificationError,
    estimate_describing_function,
    multisine_describing_function,
)
from .linearity import LinearityTest, linearity_test
from .local_loop import LocalLoop, local_loop
from .loop import LoopMeasures, crossover, loop_measures, with_local_estimate
from .operator_fit import McRuerFit, fit_mcruer
from .resolution import crossover_segment, needed_trial_s
from .scores import Scores, course_keeping_scores
from .stationarity import StationarityTest, stationarity_test

__all__ = ["TrialAnalysis", "analyze_trial", "AnalysisOptions", "METHODS", "LOW_COHERENCE",
           "LOOP_ESTIMATORS"]

LOOP_ESTIMATORS = ("local", "band")
"""Where crossover, margin and lead come from (not for fc, which reads them from the
multisine's lines): ``local`` (default), the local polynomial model at the crossover
(analysis.helmsman.local_loop), or ``band``, the describing function's bins with the
band's intervals (the estimate before issue 32; biased low by the Welch window)."""

METHODS = ("auto", "welch", "multitaper", "fc")
"""Estimators: ``auto`` (fc on a multisine trial, else welch), Welch cross-spectra,
multitaper, and the Fourier-coefficient method of a multisine trial."""

LOW_COHERENCE = 0.5
"""i - delta* coherence under which a frequency is flagged."""


@dataclass(frozen=True)
class AnalysisOptions:
    """Spectral settings (Welch segment in samples ``nperseg`` or seconds
    ``segment_s``, default chosen from the trial and ship; window, overlap), the
    estimator ``method`` (METHODS), the band (rad/s; its lower end is raised to the
    lowest frequency the estimate resolves) and confidence of the describing
    function, and the heading tolerance."""

    nperseg: int | None = None
    window: str = "hann"
    overlap: float = 0.75
    method: str = "auto"
    band: tuple[float, float] = (0.0, 1.0)
    confidence: float = 0.95
    tolerance_deg: float = 2.0
    fit: bool = True
    prewhiten: bool = False
    segment_s: float | None = None
    loop_estimator: str = "local"
    include_flagged: tuple[str, ...] = ()
    """Flags whose trials still enter the study's loop measures (analysis.helmsman.
    inclusion; not an estimator setting: the trial's own analysis is the same)."""

    def __post_init__(self):
        if self.loop_estimator not in LOOP_ESTIMATORS:
            raise ValueError(f"--loop-estimator {self.loop_estimator!r}: choose from "
                             f"{', '.join(LOOP_ESTIMATORS)}")
        unknown = [f for f in self.include_flagged if f not in INCLUDABLE_FLAGS]
        if unknown:
            raise ValueError(f"--include-flagged {', '.join(unknown)}: not a flag that can be "
                             f"let in; choose from {', '.join(INCLUDABLE_FLAGS)}")

    def to_dict(self) -> dict:
        return {"method": self.method, "segment_s": self.segment_s, "overlap": self.overlap,
                "window": self.window, "prewhiten": self.prewhiten, "band": list(self.band),
                "confidence": self.confidence, "loop_estimator": self.loop_estimator}


@dataclass
class TrialAnalysis:
    """One analysed course-keeping trial; ``meta`` is the sidecar (status, events)."""

    key: str
    spec: TrialSpec
    meta: dict
    ship: ShipParams
    frame: pd.DataFrame
    scores: Scores
    theta_c_deg: float
    omega_theta_c: float
    df: DescribingFunction | None = None
    spectra: CrossSpectra | None = None
    loop: LoopMeasures | None = None
    local: LocalLoop | None = None
    local_failure: str = ""
    fit: McRuerFit | None = None
    linearity: LinearityTest | None = None
    stationarity: StationarityTest | None = None
    flags: list[str] = field(default_factory=list)
    loop_as_measured: LoopMeasures | None = None
    withheld: dict[str, str] = field(default_factory=dict)
    predicted_crossover_rad_s: float | None = None
    needed_trial_s: float | None = None
    options: AnalysisOptions | None = None
    notes: list[str] = field(default_factory=list)
    experimenter_notes: list[dict] = field(default_factory=list)
    kind = "course"

    def flag(self, code: str, message: str) -> None:
        """Raise quality flag ``code`` (a key of analysis.helmsman.flags.QUALITY_FLAGS)
        with its sentence in the notes."""
        if code not in QUALITY_FLAGS:
            raise KeyError(f"quality flag {code!r} is not in analysis/helmsman/flags.py")
        if code not in self.flags:
            self.flags.append(code)
            self.notes.append(f"{code}: {message}")

    def to_dict(self, arrays: bool = True) -> dict:
        spec = self.spec
        loop = self.loop.to_dict() if self.loop else {}
        d = {
            "trial": spec.trial,
            "key": self.key,
            "participant": spec.participant,
            "block": spec.block,
            "sequence": spec.sequence,
            "ship": self.ship.name,
            "sea": spec.sea.name,
            "L_over_V": self.ship.L_over_V,
            "status": self.meta.get("status"),
            "theta_c_deg": self.theta_c_deg,
            "omega_theta_c": self.omega_theta_c,
            "crossover_rad_s": loop.get("crossover_rad_s"),
            "phase_margin_deg": loop.get("phase_margin_deg"),
            "helmsman_lead_deg": loop.get("helmsman_lead_deg"),
            "required_lead_at_crossover_deg": loop.get("required_lead_at_crossover_deg"),
            "crossover_at_min_lead": loop.get("crossover_at_min_lead"),
            "crossover_ci_rad_s": loop.get("crossover_ci_rad_s"),
            "phase_margin_ci_deg": loop.get("phase_margin_ci_deg"),
            "helmsman_lead_ci_deg": loop.get("helmsman_lead_ci_deg"),
            "crossover_position": loop.get("crossover_position"),
            "crossover_resolved": loop.get("crossover_resolved"),
            "loop_estimator": loop.get("estimator"),
            "loop_slope": loop.get("loop_slope"),
            "local_loop": self.local.to_dict() if self.local else None,
            "rms_heading_deg": self.scores.rms_heading_deg,
            "rms_rudder_deg": self.scores.rms_rudder_deg,
            "coherence_mean": self.df.coherence_mean() if self.df else None,
            "remnant_share": self.df.remnant_share if self.df else None,
            "vaf": self.df.vaf if self.df else None,
            "scores": self.scores.to_dict(),
            "experimenter_notes": list(self.experimenter_notes),
            "mcruer_fit": self.fit.to_dict() if self.fit else None,
            "linearity": self.linearity.to_dict() if self.linearity else None,
            "stationarity": self.stationarity.to_dict() if self.stationarity else None,
            "flags": list(self.flags),
            "withheld": dict(self.withheld),
            "loop_as_measured": (self.loop_as_measured.to_dict() if self.withheld
                                 and self.loop_as_measured else None),
            "needed_trial_s": self.needed_trial_s,
            "predicted_crossover_rad_s": self.predicted_crossover_rad_s,
            "notes": list(self.notes),
            **questionnaire_scores(self.meta),
        }
        d["loop_width_deg"] = loop_width(self.ship.K, self.ship.alpha) / DEG
        df = self.df.to_dict() if self.df else {}
        d.update(describing_function_method=df.get("method"), band_rad_s=df.get("band_rad_s"),
                 segment_s=df.get("segment_s"), segment_chosen_by=df.get("segment_chosen_by"),
                 n_segments=df.get("n_segments"), n_averages=df.get("n_averages"),
                 lowest_resolvable_rad_s=df.get("lowest_resolvable_rad_s"),
                 confidence=df.get("confidence"),
                 estimator_options=self.options.to_dict() if self.options else None)
        include = self.options.include_flagged if self.options else ()
        d["excluded_from_study"] = (None if self.spec.practice else
                                    exclusion_reason(d, include))
        if arrays:
            d.update({k: df.get(k, []) for k in _BIN_FIELDS})
        return json_safe(d)


_BIN_FIELDS = ("omega", "gain_db", "phase_deg", "coherence", "radius", "gain_lo_db",
               "gain_hi_db", "phase_halfwidth_deg", "resolved")
"""Per-frequency fields of the JSON (inside the band)."""


def questionnaire_scores(meta: dict) -> dict:
    """The subjective ratings a station stored in a sidecar (None where not asked or
    skipped): raw and weighted NASA-TLX (0-100), handling-qualities rating (1-10)."""
    q = meta.get("questionnaires") or {}
    tlx, hq = q.get("tlx") or {}, q.get("handling") or {}
    return {"tlx_raw": tlx.get("raw"), "tlx_weighted": tlx.get("weighted"),
            "handling_rating": hq.get("rating")}


def analyze_trial(frame: pd.DataFrame, spec: TrialSpec, meta: dict | None = None,
                  key: str = "", options: AnalysisOptions = AnalysisOptions(),
                  ship: ShipParams | None = None) -> TrialAnalysis:
    """Analyse one trial. ``meta`` is its sidecar (status, multisine design); ``ship``
    overrides the spec's ship (e.g. after replay)."""
    meta = meta or {}
    ship = ship or spec.ship
    dt, run_in = spec.dt, spec.run_in_s
    part = frame[frame["t_s"] >= run_in - 1e-9].reset_index(drop=True)
    notes = []
    if len(part) < len(frame) * 0.05 or len(part) < 20:
        notes.append(f"only {len(part)} samples after the {run_in:g} s run-in")
    nan_cols = [c for c in ("heading_error_deg", "helm_cmd_deg", "rudder_deg", "disturbance_degps")
                if part[c].isna().any()]
    if nan_cols:
        notes.append(f"NaN samples in {nan_cols}; scores ignore them, identification is skipped")
    scores = course_keeping_scores(part, dt, options.tolerance_deg)
    pc = phase_compensation(ship)
    out = TrialAnalysis(key, spec, meta, ship, frame, scores, pc.theta_c / DEG, pc.omega,
                        notes=notes, options=options)
    if nan_cols or len(part) < 20:
        return out
    i = part["disturbance_radps"].to_numpy()
    e = part["heading_error_deg"].to_numpy() * DEG
    d = part["helm_cmd_rad"].to_numpy()
    method = options.method
    if method not in METHODS:
        raise ValueError(f"method must be one of {list(METHODS)}, got {method!r}")
    if method == "auto":
        method = "fc" if meta.get("multisine") else "welch"
    try:
        if method == "fc":
            if not meta.get("multisine"):
                raise IdentificationError("the Fourier-coefficient method (fc) needs a multisine "
                                          "trial; this one has a random disturbance (use welch "
                                          "or multitaper)")
            design = MultisineDesign.from_dict(meta["multisine"])
            out.df = multisine_describing_function(i, e, d, dt, design.lines, design.period_s,
                                                   band=options.band, confidence=options.confidence)
            _, out.spectra = _spectra_or_none(i, e, d, dt, options, pc.omega)
        else:
            out.df, out.spectra = _estimate(i, e, d, dt, options, pc.omega, method)
        notes.extend(out.df.notes)
    except IdentificationError as exc:
        notes.append(f"describing function not estimated: {exc}")
        return out
    out.loop = loop_measures(out.df, ship)
    _fit(out, options)
    if method == "welch" and options.segment_s is None and options.nperseg is None:
        _adapt_to_a_low_crossover(out, i, e, d, dt, options)
    if method != "fc" and options.loop_estimator == "local":
        _local_estimate(out, i, e, d, dt, options)
    out.linearity = linearity_test(e, d, dt)
    out.stationarity = stationarity_test(i, e, d, dt, options.band, options.confidence)
    _raise_flags(out, spec)
    _withhold_untrusted(out)
    return out


_WITHHELD = ("crossover_rad_s", "phase_margin_deg", "helmsman_lead_deg")


def _withhold_reasons(out: TrialAnalysis) -> dict:
    """Why the loop measures cannot be trusted: {flag: (reason, the flag's note, or None
    for a flag already raised)}, empty when they can (module docstring)."""
    loop = out.loop
    reasons = {}
    if loop is None or not np.isfinite(loop.crossover_rad_s):
        return reasons
    if "nonlinear" in out.flags:
        reasons["nonlinear"] = ("the helmsman is not linear", None)
    if out.local_failure:
        reasons["loop_unidentified"] = ("the local estimate does not identify the loop",
                                        out.local_failure)
    if loop.phase_margin_ci_deg is None:
        reasons["interval_unbounded"] = ("no interval bounds them", "the confidence band is "
                                         "too wide to bound the crossover (some G_H inside it "
                                         "never cross |L| = 1 in the band)")
    if abs(loop.phase_margin_deg) > 180 or abs(loop.helmsman_lead_deg) > 180:
        reasons["implausible_loop"] = ("a margin or lead beyond +-180 deg", f"the measured "
                                       f"margin ({loop.phase_margin_deg:.0f} deg) or lead "
                                       f"({loop.helmsman_lead_deg:.0f} deg) lies beyond +-180 deg")
    lo, hi = out.df.band
    if not lo <= loop.crossover_rad_s <= hi:
        note = (f"the crossover ({loop.crossover_rad_s:.3f} rad/s) lies outside the analysed "
                f"band ({lo:.3f}-{hi:.3f} rad/s)")
        first = reasons.get("implausible_loop")             # a flag keeps its first note
        reasons["implausible_loop"] = ("a crossover outside the analysed band",
                                       first[1] if first else note)
    return reasons


def _withhold_untrusted(out: TrialAnalysis) -> None:
    """Withhold the loop measures that cannot be trusted (:func:`_withhold_reasons`)."""
    loop = out.loop_as_measured = out.loop
    found = _withhold_reasons(out)
    for code, (_, note) in found.items():
        if note is not None:
            out.flag(code, note)
    reasons = {code: why for code, (why, _) in found.items()}
    if not reasons:
        return
    nan = float("nan")
    out.loop = replace(loop, crossover_rad_s=nan, phase_margin_deg=nan, helmsman_lead_deg=nan,
                       required_lead_at_crossover_deg=nan, crossover_at_min_lead=None,
                       crossover_ci_rad_s=None, phase_margin_ci_deg=None,
                       helmsman_lead_ci_deg=None)
    out.withheld = {name: "; ".join(reasons.values()) for name in _WITHHELD}
    out.notes.append(f"withheld: crossover, phase margin and helmsman lead are not reported "
                     f"({'; '.join(reasons.values())}); as measured they were "
                     f"{loop.crossover_rad_s:.3f} rad/s, {loop.phase_margin_deg:.1f} deg and "
                     f"{loop.helmsman_lead_deg:.1f} deg (loop_as_measured in the JSON)")


def _local_estimate(out: TrialAnalysis, i, e, d, dt, options: AnalysisOptions) -> None:
    """Crossover, margin, lead and intervals from the local polynomial model, started
    from the band's crossover; ``local_failure`` says why when it does not identify
    the loop (analysis.helmsman.local_loop)."""
    loop = out.loop
    if not np.isfinite(loop.crossover_rad_s):
        return
    out.local = local_loop(i, e, d, dt, out.ship, loop.crossover_rad_s,
                           loop.helmsman_lead_deg, options.confidence)
    if out.local is None:
        out.local_failure = (f"the local model of G_H around {loop.crossover_rad_s:.3f} rad/s "
                             "never crosses |L| = 1, so the crossing the describing "
                             "function's bins show is not confirmed")
    elif not out.local.identified:
        out.local_failure = out.local.reason
    else:
        out.loop = with_local_estimate(loop, out.local, out.ship)


def _fit(out: TrialAnalysis, options: AnalysisOptions) -> None:
    out.fit = None
    if options.fit:
        try:
            out.fit = fit_mcruer(out.df)
        except ValueError as exc:
            out.notes.append(f"McRuer fit skipped: {exc}")


def predicted_crossover(df: DescribingFunction, fit: McRuerFit | None, ship: ShipParams
                        ) -> float | None:
    """Where the loop crosses over below the band, from the measured operator: the
    McRuer fit (which carries the measured gain and lead to low frequencies, where a
    McRuer operator's gain levels off at Kp) times the gear and ship model, searched
    down to 1/50 of the band's lowest frequency; None without a fit or a crossing."""
    if fit is None:
        return None
    w = np.logspace(np.log10(df.band[0] / 50), np.log10(df.band[0]), 600)
    mag = np.abs(fit.response(w) * plant_response(ship, w))
    wc, _ = crossover(w, mag, np.zeros_like(w))
    return float(wc) if np.isfinite(wc) else None


def _adapt_to_a_low_crossover(out, i, e, d, dt, options) -> None:
    """A crossover below the band: predict it from the measured operator; when the
    record holds a segment long enough to resolve it, estimate again with that segment
    (``segment_chosen_by`` "crossover"), else keep the prediction for the trial length
    needed (issue 32 item 5)."""
    loop = out.loop
    low_edge = (loop.crossover_position == "edge"
                and loop.crossover_rad_s < np.sqrt(out.df.band[0] * out.df.band[1]))
    if loop.crossover_position != "below" and not low_edge:
        return
    out.predicted_crossover_rad_s = (loop.crossover_rad_s if low_edge else
                                     predicted_crossover(out.df, out.fit, out.ship))
    if out.predicted_crossover_rad_s is None:
        return
    res = crossover_segment(out.predicted_crossover_rad_s, i.size, dt)
    if res is None:
        return
    try:
        df, spectra = estimate_describing_function(
            i, e, d, dt, nperseg=res.nperseg, window=options.window, overlap=options.overlap,
            band=options.band, confidence=options.confidence, prewhiten=options.prewhiten)
    except IdentificationError:
        return
    df = replace(df, resolution=res)
    where = ("at the low edge of its band" if low_edge else "below its band; the McRuer fit "
             f"puts it near {out.predicted_crossover_rad_s:.4f} rad/s")
    out.notes.append(f"the first estimate ({out.df.resolution.segment_s:.0f}-s segments) put "
                     f"the crossover {where}, so the describing function was estimated again "
                     f"with {res.segment_s:.0f}-s segments")
    out.df, out.spectra = df, spectra
    out.notes.extend(df.notes)
    out.loop = loop_measures(df, out.ship)
    _fit(out, options)


def _estimate(i, e, d, dt, options, omega_ship, method="welch"):
    return estimate_describing_function(
        i, e, d, dt, method=method, nperseg=options.nperseg, segment_s=options.segment_s,
        omega_ship=omega_ship, window=options.window, overlap=options.overlap,
        band=options.band, confidence=options.confidence, prewhiten=options.prewhiten)


def _spectra_or_none(i, e, d, dt, options, omega_ship):
    try:
        return _estimate(i, e, d, dt, options, omega_ship)
    except IdentificationError:
        return None, None


def _raise_flags(out: TrialAnalysis, spec: TrialSpec) -> None:
    """The quality flags of an estimate (see the module docstring)."""
    df, loop = out.df, out.loop
    m = df.in_band()
    w, coh = df.omega[m], df.coherence[m]
    low = coh < LOW_COHERENCE
    if low.any():
        out.flag("low_coherence", f"coherence i - delta* under {LOW_COHERENCE} at {int(low.sum())}"
                 f" of {low.size} frequencies ({w[low].min():.3f}-{w[low].max():.3f} rad/s): "
                 "the remnant or a nonlinearity dominates there")
    if np.isfinite(df.remnant_share) and df.remnant_share > 0.5:
        out.flag("high_remnant", f"{100 * df.remnant_share:.0f} % of the helm command's power in "
                 "the band is not coherent with the disturbance")
    lt = out.linearity
    if lt is not None and lt.nonlinear:
        why = []
        if "reset" in lt.evidence:
            why.append(f"nonlinear terms of the heading error explain "
                       f"{100 * lt.nonlinear_share:.0f} % of what a linear model leaves (over "
                       f"{100 * lt.threshold:.0f} %: a dead band or a rate limit)")
        if "distribution" in lt.evidence:
            why.append(f"the helm's amplitude distribution is {lt.distribution_distance:.2f} "
                       f"(over {lt.distance_threshold:.2f}) from the shape a linear operator "
                       "would give (a relay, bang-bang helm or a saturation)")
        out.flag("nonlinear", "the helmsman does not act as a linear operator: "
                 + "; ".join(why) + "; the describing function is an equivalent linear gain "
                 "only")
    st = out.stationarity
    if st is not None and st.time_varying:
        out.flag("time_varying", f"the helmsman's gain changed by {st.drift_db:+.1f} dB "
                 f"(+-{st.drift_se_db:.1f} dB) from the first half of the trial to the second: "
                 "the describing function and the loop measures are those of an average "
                 "operator")
    lowest = df.band[0]
    where = loop.crossover_position
    predicted = out.predicted_crossover_rad_s
    if where == "below" and predicted is not None:
        out.needed_trial_s = needed_trial_s(predicted, spec.run_in_s)
        out.flag("trial_too_short", f"the measured operator (its McRuer fit with the gear and "
                 f"ship model) puts the crossover near {predicted:.4f} rad/s, below the "
                 f"{lowest:.3f} rad/s this trial resolves; a trial of at least "
                 f"{out.needed_trial_s / 60:.0f} min ({out.needed_trial_s:.0f} s) would be needed")
    elif out.omega_theta_c < lowest and where != "inside":
        out.needed_trial_s = needed_trial_s(out.omega_theta_c, spec.run_in_s)
        out.flag("trial_too_short", f"this ship's loop is expected to cross over near "
                 f"{out.omega_theta_c:.3f} rad/s (its minimum-lead frequency), but the trial "
                 f"resolves only from {lowest:.3f} rad/s up; a trial of at least "
                 f"{out.needed_trial_s / 60:.0f} min ({out.needed_trial_s:.0f} s) would be needed")
    if where == "below":
        out.flag("crossover_below_band", f"the loop gain is under 1 at the lowest analysed "
                 f"frequency ({lowest:.3f} rad/s): the crossover lies below what this trial "
                 "resolves, so no crossover, margin or lead is reported")
    elif where == "above":
        out.flag("crossover_above_band", f"the loop gain is over 1 up to {df.band[1]:.3f} rad/s: "
                 "the crossover lies above the analysed band")
    elif where == "edge":
        out.flag("crossover_at_band_edge", f"the crossover ({loop.crossover_rad_s:.3f} rad/s) is "
                 "within one frequency of the band's edge: margin and lead are extrapolated")
    if loop.crossover_resolved is False:
        shown = loop.phase_margin_ci_deg and not _withhold_reasons(out)
        local = loop.estimator == "local"
        out.flag("crossover_imprecise", (
            "the local model's crossover interval leaves |L| there uncertain by more than "
            "+-1 dB" if local else "the estimate around the crossover is not resolved to +-1 dB")
            + (" (see the intervals)" if shown else "")
            + ("; where the sea excites the loop weakly such margins have read low, outside "
               "their intervals more often than 5 % (docs/analysis.md)" if local and shown else ""))
