"""Analysis of one course-keeping trial from its samples and typed spec (no file
access here).

Order: scores (always), then the helmsman's describing function (2.6) (the Fourier
method for multisine trials, else Welch cross-spectra), loop measures and a
McRuer fit. Whatever cannot be estimated is explained in ``notes`` and the rest is
still reported.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import pandas as pd

from sim.disturbance import MultisineDesign
from sim.frequency import phase_compensation
from sim.ship import ShipParams, loop_width
from sim.units import DEG
from specs.course import TrialSpec

from ..report.jsonsafe import json_safe
from .cross_spectra import CrossSpectra
from .describing_function import (
    DescribingFunction,
    IdentificationError,
    estimate_describing_function,
    multisine_describing_function,
)
from .loop import LoopMeasures, loop_measures
from .operator_fit import McRuerFit, fit_mcruer
from .scores import Scores, course_keeping_scores

__all__ = ["TrialAnalysis", "analyze_trial", "AnalysisOptions"]


@dataclass(frozen=True)
class AnalysisOptions:
    """Spectral settings (Welch segment length in samples, window, overlap), the band
    (rad/s) and confidence of the describing function, and the heading tolerance."""

    nperseg: int | None = None
    window: str = "hann"
    overlap: float = 0.75
    method: str = "welch"
    band: tuple[float, float] = (0.05, 1.0)
    confidence: float = 0.95
    tolerance_deg: float = 2.0
    fit: bool = True
    prewhiten: bool = False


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
    fit: McRuerFit | None = None
    notes: list[str] = field(default_factory=list)
    kind = "course"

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
            "rms_heading_deg": self.scores.rms_heading_deg,
            "rms_rudder_deg": self.scores.rms_rudder_deg,
            "coherence_mean": self.df.coherence_mean() if self.df else None,
            "remnant_share": self.df.remnant_share if self.df else None,
            "vaf": self.df.vaf if self.df else None,
            "scores": self.scores.to_dict(),
            "mcruer_fit": self.fit.to_dict() if self.fit else None,
            "notes": list(self.notes),
            **questionnaire_scores(self.meta),
        }
        d["loop_width_deg"] = loop_width(self.ship.K, self.ship.alpha) / DEG
        if arrays:
            df = self.df.to_dict() if self.df else {}
            d.update(describing_function_method=df.get("method"), omega=df.get("omega", []),
                     gain_db=df.get("gain_db", []), phase_deg=df.get("phase_deg", []),
                     coherence=df.get("coherence", []))
        return json_safe(d)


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
                        notes=notes)
    if nan_cols or len(part) < 20:
        return out
    i = part["disturbance_radps"].to_numpy()
    e = part["heading_error_deg"].to_numpy() * DEG
    d = part["helm_cmd_rad"].to_numpy()
    try:
        if meta.get("multisine"):
            design = MultisineDesign.from_dict(meta["multisine"])
            out.df = multisine_describing_function(i, e, d, dt, design.lines, design.period_s,
                                                   band=options.band, confidence=options.confidence)
            _, out.spectra = _spectra_or_none(i, e, d, dt, options)
        else:
            out.df, out.spectra = estimate_describing_function(
                i, e, d, dt, method=options.method, nperseg=options.nperseg,
                window=options.window, overlap=options.overlap, band=options.band,
                confidence=options.confidence, prewhiten=options.prewhiten)
        notes.extend(out.df.notes)
    except IdentificationError as exc:
        notes.append(f"describing function not estimated: {exc}")
        return out
    out.loop = loop_measures(out.df, ship)
    if out.loop.crossover_at_min_lead is None:
        notes.append("no gain crossover inside the analysed band")
    if options.fit:
        try:
            out.fit = fit_mcruer(out.df)
        except ValueError as exc:
            notes.append(f"McRuer fit skipped: {exc}")
    return out


def _spectra_or_none(i, e, d, dt, options):
    try:
        return estimate_describing_function(i, e, d, dt, nperseg=options.nperseg,
                                            window=options.window, overlap=options.overlap,
                                            band=options.band)
    except IdentificationError:
        return None, None
