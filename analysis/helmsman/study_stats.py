"""Study-level statistics of course-keeping trials: per condition, across participants
(the thesis's question, ch. 2.5-2.6: how do score, crossover and the helmsman's lead
change as the ship needs more lead, -theta_c, and is ~30 deg the most a helmsman
supplies (conclusion (2) of ch. 2.6)?).

A condition is (ship, sea state, instrument set; ``all`` for every instrument). Practice trials and trials that did
not complete are left out.

The loop measures (crossover, phase margin, lead) use only the trials the analysis could
identify (analysis.helmsman.inclusion: flagged trials are left out of them, with the
reason, while their scores count); ``inclusion_table`` says per condition how many trials
there were, how many the loop measures use, and why the others were left out. Each participant's trials of a condition are averaged
first, so every participant counts once; then per condition the mean, standard
deviation and the 95 % confidence interval of the mean (Student t, n - 1 degrees of
freedom; none with one participant). Conditions are compared within participants by
the Friedman test (scipy.stats.friedmanchisquare; the Wilcoxon signed-rank test,
scipy.stats.wilcoxon, for two conditions) over the participants who did every
condition. Learning is the score against a trial's position in the participant's
session, with a least-squares slope (scipy.stats.linregress).

Every table is tidy (one row per observation of one quantity) so that it goes to CSV
as it is.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

from shiphandling.specs.course import INSTRUMENTS

from .inclusion import (
    EXCLUDING_FLAGS,
    INCLUDABLE_FLAGS,
    LOOP_MEASURES,
    NO_CROSSOVER,
    exclusion_reason,
    loop_values,
)

__all__ = ["MEASURES", "CONDITION", "LOOP_MEASURES", "EXCLUDING_FLAGS", "trial_rows",
           "participant_means", "condition_table", "compare_conditions",
           "describing_function_by_condition", "learning_table", "inclusion_table",
           "exclusion_reason", "excluded_text", "counted", "condition_of", "summary",
           "INCLUDABLE_FLAGS", "HUMAN_LEAD_LIMIT_DEG", "IMPRECISE_FLAG", "IMPRECISE_MEANING"]

MEASURES = ("rms_heading_deg", "rms_rudder_deg", "crossover_rad_s", "phase_margin_deg",
            "helmsman_lead_deg", "tlx_weighted", "handling_rating")
"""Per-trial quantities summarised per condition."""

CONDITION = ("ship", "sea", "instruments")

HUMAN_LEAD_LIMIT_DEG = 30.0
"""The phase lead a helmsman can supply, about 30 deg (ch. 2.3.2 and conclusion (2) of
ch. 2.6; 60 deg at most)."""


def instrument_set(instruments) -> str:
    """A condition's instruments: ``all``, or the names joined by ``+``."""
    return "all" if set(instruments) == set(INSTRUMENTS) else "+".join(instruments)


def counted(a) -> bool:
    """Whether a trial enters the study statistics: complete and not practice."""
    return not a.spec.practice and a.meta.get("status") in (None, "complete")


def condition_of(a) -> tuple[str, str, str]:
    """A trial's condition: (ship, sea, instrument set)."""
    return (a.ship.name, a.spec.sea.name, instrument_set(a.spec.instruments))


def _include_flagged(a) -> tuple[str, ...]:
    return tuple(getattr(a.options, "include_flagged", ()) or ()) if a.options else ()


def trial_rows(analyses) -> pd.DataFrame:
    """One row per complete, non-practice trial: participant, condition, -theta_c,
    position in the session, the measures (the loop measures NaN where the inclusion
    rule leaves them out), the trial's ``flags`` (``;``-joined) and ``excluded`` (the
    reason, or empty)."""
    rows = []
    for a in filter(counted, analyses):
        d = a.to_dict(arrays=False)
        why = d["excluded_from_study"]          # the rule, applied by the trial's to_dict
        loop = loop_values(d, _include_flagged(a))
        values = {m: (None if why else loop[m]) if m in LOOP_MEASURES else d.get(m)
                  for m in MEASURES}
        rows.append({"participant": d["participant"], **dict(zip(CONDITION, condition_of(a))),
                     "required_lead_deg": -d["theta_c_deg"], "sequence": d["sequence"],
                     **values, "flags": ";".join(d.get("flags") or ()), "excluded": why or "",
                     "lost_control": bool((d.get("scores") or {}).get("lost_control"))})
    frame = pd.DataFrame(rows, columns=["participant", *CONDITION, "required_lead_deg",
                                        "sequence", *MEASURES, "flags", "excluded",
                                        "lost_control"])
    if not frame.empty:
        frame["position"] = (frame.groupby("participant")["sequence"].rank(method="first")
                             .astype(int))
    return frame.astype({m: float for m in MEASURES})


def participant_means(rows: pd.DataFrame) -> pd.DataFrame:
    """Each participant's mean of each measure per condition."""
    keys = ["participant", *CONDITION, "required_lead_deg"]
    return rows.groupby(keys, as_index=False)[list(MEASURES)].mean()


IMPRECISE_FLAG = "crossover_imprecise"
"""The flag counted among the trials used (``used_imprecise``): |L| at the crossover not
known to +-1 dB. Such trials stay in the loop measures; where the sea excites the loop
weakly their margins have read low (docs/analysis.md, "Kept (2026-12-24, last)")."""
IMPRECISE_MEANING = ("trials used whose |L| at the crossover is not known to +-1 dB "
                     f"({IMPRECISE_FLAG}); where the sea excites the loop weakly such margins "
                     "have read up to 15 deg low on average, outside their intervals in up "
                     "to a third of trials (docs/analysis.md)")
"""What the per-ship summary and the study page say the imprecise count means."""


def inclusion_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Per condition: trials, trials the loop measures use (``used``; ``used_imprecise``
    of them flagged IMPRECISE_FLAG), and the trials left out by each reason (columns
    ``excluded_<reason>``, 0 when none)."""
    if rows.empty:
        return pd.DataFrame(columns=[*CONDITION, "required_lead_deg", "trials", "used",
                                     "used_imprecise"])
    reasons = [r for r in (*EXCLUDING_FLAGS, NO_CROSSOVER) if (rows["excluded"] == r).any()]
    out = []
    for cond, g in rows.groupby([*CONDITION, "required_lead_deg"], sort=False):
        used = g["excluded"] == ""
        imprecise = g["flags"].map(lambda f: IMPRECISE_FLAG in f.split(";"))
        out.append({**dict(zip([*CONDITION, "required_lead_deg"], cond)), "trials": len(g),
                    "used": int(used.sum()), "used_imprecise": int((used & imprecise).sum()),
                    **{f"excluded_{r}": int((g["excluded"] == r).sum()) for r in reasons}})
    return pd.DataFrame(out).sort_values("required_lead_deg", kind="stable", ignore_index=True)


def excluded_text(row) -> str:
    """``2 nonlinear, 1 no crossover`` from an inclusion_table row ('' when none)."""
    return ", ".join(f"{int(n)} {k[len('excluded_'):].replace('_', ' ')}"
                     for k, n in row.items() if k.startswith("excluded_") and n)


def summary(values: np.ndarray) -> dict:
    """n, mean, sd and the 95 % CI of the mean (Student t) of the finite values."""
    v = values[np.isfinite(values)]
    n = int(v.size)
    mean = float(v.mean()) if n else float("nan")
    sd = float(v.std(ddof=1)) if n > 1 else float("nan")
    half = float(stats.t.ppf(0.975, n - 1) * sd / np.sqrt(n)) if n > 1 else float("nan")
    return {"n_participants": n, "mean": mean, "sd": sd, "ci_lo": mean - half, "ci_hi": mean + half}


def condition_table(means: pd.DataFrame) -> pd.DataFrame:
    """Per condition and measure: participants, mean, sd and 95 % CI of the mean."""
    out = []
    for cond, g in means.groupby([*CONDITION, "required_lead_deg"], sort=False):
        for m in MEASURES:
            s = summary(g[m].to_numpy(float))
            if s["n_participants"]:
                out.append(dict(zip([*CONDITION, "required_lead_deg"], cond), measure=m, **s))
    table = pd.DataFrame(out, columns=[*CONDITION, "required_lead_deg", "measure",
                                       "n_participants", "mean", "sd", "ci_lo", "ci_hi"])
    return table.sort_values(["required_lead_deg", "measure"], kind="stable", ignore_index=True)


def compare_conditions(means: pd.DataFrame) -> pd.DataFrame:
    """Per measure, the within-participant comparison of the conditions (Friedman; the
    Wilcoxon signed-rank test for two), over participants with every condition."""
    out = []
    label = means[list(CONDITION)].astype(str).agg(" / ".join, axis=1)
    for m in MEASURES:
        wide = means.assign(condition=label).pivot_table(index="participant", columns="condition",
                                                         values=m, aggfunc="mean")
        wide = wide.dropna()
        k, n = wide.shape[1], wide.shape[0]
        row = {"measure": m, "k_conditions": k, "n_participants": n, "test": None,
               "statistic": float("nan"), "p_value": float("nan")}
        if k >= 2 and n >= 2 and np.ptp(wide.to_numpy(), axis=1).any():
            if k == 2:
                r = stats.wilcoxon(wide.iloc[:, 0], wide.iloc[:, 1])
                row.update(test="Wilcoxon signed-rank")
            else:
                r = stats.friedmanchisquare(*(wide[c] for c in wide.columns))
                row.update(test="Friedman")
            row.update(statistic=float(r.statistic), p_value=float(r.pvalue))
        out.append(row)
    return pd.DataFrame(out)


def describing_function_by_condition(analyses, n_omega: int = 30) -> pd.DataFrame:
    """Per condition, on a log grid over the frequencies every trial of it reports: the
    mean gain (dB) and phase (deg) of G_H across participants with their 95 % CI (each
    participant's trials averaged first)."""
    per = {}
    for a in filter(counted, analyses):
        m = a.df.in_band() if a.df is not None else np.zeros(0, bool)
        if m.sum() >= 2:
            per.setdefault(condition_of(a), []).append((a.spec.participant, a.df.omega[m],
                                             a.df.gain_db[m], np.degrees(a.df.phase[m])))
    out = []
    for cond, trials in per.items():
        lo = max(t[1][0] for t in trials)
        hi = min(t[1][-1] for t in trials)
        if not hi > lo:
            continue
        grid = np.geomspace(lo, hi, n_omega)
        by_person: dict[str, list] = {}
        for person, w, g, p in trials:
            by_person.setdefault(person, []).append(
                (np.interp(np.log(grid), np.log(w), g), np.interp(np.log(grid), np.log(w), p)))
        gains = np.array([np.mean([t[0] for t in v], axis=0) for v in by_person.values()])
        phases = np.array([np.mean([t[1] for t in v], axis=0) for v in by_person.values()])
        for j, w in enumerate(grid):
            g, p = summary(gains[:, j]), summary(phases[:, j])
            out.append(dict(zip(CONDITION, cond), omega=float(w), n_participants=g["n_participants"],
                            gain_db=g["mean"], gain_ci_lo=g["ci_lo"], gain_ci_hi=g["ci_hi"],
                            phase_deg=p["mean"], phase_ci_lo=p["ci_lo"], phase_ci_hi=p["ci_hi"]))
    return pd.DataFrame(out, columns=[*CONDITION, "omega", "n_participants", "gain_db",
                                      "gain_ci_lo", "gain_ci_hi", "phase_deg", "phase_ci_lo",
                                      "phase_ci_hi"])


def learning_table(rows: pd.DataFrame, score: str = "rms_heading_deg") -> tuple[pd.DataFrame, dict]:
    """The score by position in the session (mean and 95 % CI across participants), and
    its least-squares slope per position with the slope's p-value (a row in the shape
    of compare_conditions')."""
    table = pd.DataFrame(
        [dict(position=int(pos), measure=score, **summary(g[score].to_numpy(float)))
         for pos, g in rows.groupby("position")] if not rows.empty else [],
        columns=["position", "measure", "n_participants", "mean", "sd", "ci_lo", "ci_hi"])
    ok = rows[["position", score]].dropna() if not rows.empty else rows
    slope = {"measure": f"{score} against position", "k_conditions": None,
             "n_participants": int(rows["participant"].nunique()) if not rows.empty else 0,
             "test": "least-squares slope per trial", "statistic": float("nan"),
             "p_value": float("nan"), "n_trials": int(len(ok)), "ci_lo": float("nan"),
             "ci_hi": float("nan")}
    if len(ok) >= 3 and ok["position"].nunique() > 1:
        r = stats.linregress(ok["position"], ok[score])
        half = float(stats.t.ppf(0.975, len(ok) - 2) * r.stderr)
        slope.update(statistic=float(r.slope), p_value=float(r.pvalue),
                     ci_lo=float(r.slope) - half, ci_hi=float(r.slope) + half)
    return table, slope
