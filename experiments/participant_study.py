"""``study predict``: participant models from a study, their leave-one-ship-out
cross-validation and their prediction on another ship (docs/prediction.md).

The study's main trials (course keeping; practice trials left out) are analysed with the
default options; each participant's trials give their model
(analysis.helmsman.participant_model). Cross-validation: for every participant and every
ship they steered, the model fitted to their trials on the other ships predicts that
ship's trial (same sea and timing; experiments.prediction), and the prediction is
compared with what their trial measured. The target: every participant's model on
``ship`` in ``sea``, and the condition's mean over participants.
"""

from __future__ import annotations

import math
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from shiphandling.analysis.helmsman.participant_model import (
    ParticipantModel, TrialEvidence, evidence_of, fit_participant, without_ship)
from shiphandling.analysis.helmsman.trial import AnalysisOptions, TrialAnalysis

from .analyze import analyze_folder, find_trials
from .data_dictionary import MODELS_FILE
from .prediction import (DEFAULT_DRAWS, MEASURES, Condition, Prediction, predict, wilson,
                         with_model_error)
from .trial_log import TrialLogError

__all__ = ["StudyPrediction", "predict_study", "study_evidence", "cross_validate",
           "CV_TARGETS", "condition_mean", "models_frame", "MODELS_FILE", "store_models"]

CV_TARGETS = {"crossover_rad_s": ("relative", 0.10), "phase_margin_deg": ("absolute", 5.0),
              "helmsman_lead_deg": ("absolute", 5.0), "rms_heading_deg": ("relative", 0.20)}
"""Issue 36's accuracy targets for linear participants: crossover within 10 %, margin and
lead within 5 deg, rms heading error within 20 %."""


def study_evidence(study: Path) -> tuple[dict[str, list[TrialEvidence]], list[str]]:
    """Each participant's main course-keeping trials' evidence, and one line per trial
    that could not be analysed."""
    by, problems = defaultdict(list), []
    for folder in find_trials([study]):
        try:
            a, _, _ = analyze_folder(folder, AnalysisOptions())
        except (TrialLogError, ValueError, KeyError, TypeError) as exc:
            problems.append(f"{folder}: {exc}")
            continue
        if not isinstance(a, TrialAnalysis) or a.spec.practice:   # course keeping only
            continue
        by[a.spec.participant].append(evidence_of(a))
    return dict(by), problems


def _condition_of(t: TrialEvidence) -> Condition:
    return Condition(t.ship, t.sea, t.duration_s, t.run_in_s, t.dt)


def _error(name: str, predicted: float, measured: float) -> float:
    kind, _ = CV_TARGETS[name]
    return (predicted - measured) / measured if kind == "relative" else predicted - measured


def _measured(t: TrialEvidence) -> dict:
    nan = float("nan")
    ok = t.usable
    return {"crossover_rad_s": (t.crossover, t.crossover * t.crossover_se_log) if ok else (nan, nan),
            "phase_margin_deg": (t.margin_deg, t.margin_se_deg) if ok else (nan, nan),
            "helmsman_lead_deg": (t.lead_deg, t.lead_se_deg) if ok else (nan, nan),
            "rms_heading_deg": (t.rms_heading_deg, 0.0)}


def cross_validate(evidence: dict[str, list[TrialEvidence]], draws: int = DEFAULT_DRAWS,
                   seed: int = 1, workers: int = 1, scheduler=None) -> tuple[list[dict], list[dict]]:
    """Leave-one-ship-out rows (one per participant, held-out trial and measure) and the
    summary per measure (module docstring)."""
    requests, held, skipped = [], [], []
    for who, trials in sorted(evidence.items()):
        for ship in sorted({t.ship.name for t in trials}):
            model = fit_participant(without_ship(trials, ship), who)
            for t in (t for t in trials if t.ship.name == ship):
                if model.predictable:
                    requests.append((model, _condition_of(t)))
                    held.append(t)
                else:
                    skipped.append({"participant": who, "ship": ship, "trial": t.key,
                                    "measure": None, "reason": model.reason})
    preds = predict(requests, draws, seed, workers=workers, scheduler=scheduler) if requests else []
    rows = []
    for p, t in zip(preds, held):
        for name in MEASURES:
            mid, lo, hi = p.values[name]
            meas, meas_se = _measured(t)[name]
            row = {"participant": p.participant, "ship": t.ship.name, "sea": t.sea.name,
                   "trial": t.key, "measure": name, "predicted": mid, "predicted_lo": lo,
                   "predicted_hi": hi, "measured": meas, "measured_se": meas_se,
                   "flags": ";".join(p.flags), "reason": None}
            if not math.isfinite(meas):
                row.update(error=None, inside=None, reason=f"not measured ({t.problem})")
            else:
                half = math.hypot((hi - lo) / 2.0, 1.96 * meas_se)
                row.update(error=_error(name, mid, meas), inside=bool(abs(mid - meas) <= half))
            rows.append(row)
        rows.append({"participant": p.participant, "ship": t.ship.name, "sea": t.sea.name,
                     "trial": t.key, "measure": "lost_control", "predicted": p.p_lost[0],
                     "predicted_lo": p.p_lost[1], "predicted_hi": p.p_lost[2],
                     "measured": float(t.lost), "measured_se": 0.0, "flags": ";".join(p.flags),
                     "error": p.p_lost[0] - float(t.lost), "inside": None, "reason": None})
    return rows + skipped, _cv_summary(rows)


def _cv_summary(rows: list[dict]) -> list[dict]:
    out = []
    for name, (kind, target) in CV_TARGETS.items():
        err = np.array([r["error"] for r in rows if r["measure"] == name and r["error"] is not None])
        inside = [r["inside"] for r in rows if r["measure"] == name and r["inside"] is not None]
        scale = 100.0 if kind == "relative" else 1.0
        out.append({"measure": name, "kind": kind, "unit": "%" if kind == "relative" else "deg",
                    "n": int(err.size),
                    "bias": float(err.mean() * scale) if err.size else None,
                    "rms_error": float(np.sqrt(np.mean(err**2)) * scale) if err.size else None,
                    "largest_error": float(np.max(np.abs(err)) * scale) if err.size else None,
                    "within_target": int(np.sum(np.abs(err) <= target)) if err.size else 0,
                    "target": target * scale,
                    "coverage": float(np.mean(inside)) if inside else None})
    lost = [r for r in rows if r["measure"] == "lost_control"]
    if lost:
        brier = float(np.mean([r["error"] ** 2 for r in lost]))
        out.append({"measure": "lost_control", "kind": "probability", "unit": "", "n": len(lost),
                    "bias": float(np.mean([r["error"] for r in lost])), "rms_error": math.sqrt(brier),
                    "largest_error": float(max(abs(r["error"]) for r in lost)),
                    "within_target": None, "target": None, "coverage": None})
    return out


def condition_mean(preds: list[Prediction]) -> dict:
    """The condition's mean over participants, per measure (median and 95 % interval
    over the draws of the mean; draws are paired by index; margin and lead with the
    model's own error, as each participant's), and P(lost) over every
    participant's draws with its Wilson interval."""
    out = {}
    for name in MEASURES:
        stack = np.vstack([p.samples[name] for p in preds]).mean(axis=0)
        out[name] = with_model_error(name, np.percentile(stack, [50, 2.5, 97.5]))
    lost = np.concatenate([p.samples["lost"] for p in preds])
    out["p_lost"] = (float(lost.mean()), *wilson(int(lost.sum()), lost.size))
    return out


@dataclass
class StudyPrediction:
    study: Path
    condition: Condition
    models: dict[str, ParticipantModel]
    predictions: list[Prediction]
    per_condition: dict
    cv_rows: list[dict]
    cv_summary: list[dict]
    draws: int
    problems: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        c = self.condition
        return {"study": str(self.study), "ship": c.ship.name, "sea": c.sea.name,
                "duration_s": c.duration_s, "run_in_s": c.run_in_s, "dt": c.dt, "draws": self.draws,
                "participants": {k: m.to_dict() for k, m in self.models.items()},
                "predictions": [p.to_dict() for p in self.predictions],
                "per_condition": {k: (list(v)) for k, v in self.per_condition.items()},
                "cross_validation": {"summary": self.cv_summary, "rows": self.cv_rows},
                "problems": self.problems}


def models_frame(models: dict[str, ParticipantModel]):
    """One row per participant (the columns of experiments.data_dictionary's model table)."""
    import pandas as pd

    from .data_dictionary import model_columns

    rows = []
    for who, m in models.items():
        row = {"participant": who, "predictable": m.predictable, "reason": m.reason or None,
               "trials": len(m.trials), "trials_used": len(m.used)}
        if m.predictable:
            sd = math.hypot(m.crossover_scale_se_log, m.crossover_scale_between_log)
            row.update(crossover_scale=m.crossover_scale,
                       crossover_scale_lo=m.crossover_scale * math.exp(-1.96 * sd),
                       crossover_scale_hi=m.crossover_scale * math.exp(1.96 * sd),
                       margin_aimed_deg=m.margin_deg[1], margin_aimed_lo_deg=m.margin_deg[0],
                       margin_aimed_hi_deg=m.margin_deg[2], lead_max_deg=m.lead_max_deg[1],
                       lead_max_lo_deg=m.lead_max_deg[0], lead_max_hi_deg=m.lead_max_deg[2],
                       lead_limit_observed=m.lead_limit_observed, margin_observed=m.margin_observed,
                       largest_lead_shown_deg=m.largest_lead_shown_deg, own_lag_s=m.own_lag_s,
                       remnant_rms_deg=m.remnant_rms_deg,
                       remnant_rms_lo_deg=m.remnant_rms_deg * math.exp(-1.96 * m.remnant_rms_sd_log),
                       remnant_rms_hi_deg=m.remnant_rms_deg * math.exp(1.96 * m.remnant_rms_sd_log),
                       remnant_omega_radps=m.remnant_omega_radps,
                       remnant_uncertain=m.remnant_uncertain)
        rows.append(row)
    return pd.DataFrame(rows).reindex(columns=model_columns())


def store_models(study: Path, models: dict[str, ParticipantModel]) -> Path:
    """Write the models beside the study (``MODELS_FILE``), replacing the rows of these
    participants and keeping the others' (a ``--participant`` run adds or updates one)."""
    import pandas as pd

    path = Path(study) / MODELS_FILE
    new = models_frame(models)
    if path.exists():
        old = pd.read_csv(path, dtype=str, keep_default_na=False)
        old = old[~old["participant"].isin(new["participant"])]
        new = pd.concat([old, new.astype(object)], ignore_index=True).sort_values("participant")
    new.to_csv(path, index=False)
    return path


def _common(values):
    return Counter(values).most_common(1)[0][0]


def predict_study(study: Path, ship, sea=None, draws: int = DEFAULT_DRAWS, seed: int = 1,
                  participant: str | None = None, workers: int = 1,
                  scheduler=None) -> StudyPrediction:
    """Models, cross-validation and the prediction on ``ship`` (ShipParams) in ``sea``
    (SeaState; default the study's most common) for a study folder. Raises ValueError
    with one line for a study no model can be fitted to."""
    evidence, problems = study_evidence(Path(study))
    if not evidence:
        raise ValueError(f"{study}: no main course-keeping trials to model")
    if participant is not None:
        if participant not in evidence:
            raise ValueError(f"{study}: no participant {participant!r} (participants: "
                             f"{', '.join(sorted(evidence))})")
        evidence = {participant: evidence[participant]}
    if all(len(v) < 2 for v in evidence.values()):
        raise ValueError(f"{study}: every participant has at most one main trial; a "
                         "participant model needs trials on at least two ships")
    models = {who: fit_participant(ts, who) for who, ts in sorted(evidence.items())}
    good = {k: m for k, m in models.items() if m.predictable}
    if not good:
        first = next(iter(models.values()))
        raise ValueError(f"{study}: no participant can be modelled (e.g. {first.participant}: "
                         f"{first.reason})")
    trials = [t for ts in evidence.values() for t in ts]
    cond = Condition(ship, sea or _common([t.sea for t in trials]),
                     _common([t.duration_s for t in trials]), _common([t.run_in_s for t in trials]),
                     _common([t.dt for t in trials]))
    preds = predict([(m, cond) for m in good.values()], draws, seed, workers=workers,
                    scheduler=scheduler)
    rows, summary = cross_validate(evidence, draws, seed, workers, scheduler)
    return StudyPrediction(Path(study), cond, models, preds, condition_mean(preds), rows, summary,
                           draws, problems)
