"""HTML for course-keeping trials: one page per trial, and the course-keeping section
of a study page (scores against theta_c, learning curves)."""

from __future__ import annotations

import html
import math
import os
from pathlib import Path

import pandas as pd

from ..report.html import fmt as _fmt
from ..report.html import page as _page
from ..report.html import table
from ..report.notes import notes_html
from ..report.rounding import with_interval
from .figures import plot_learning_curves, plot_ratings, plot_study_scores, trial_figures
from .operator_fit import MODELS
from .scores import learning_curves
from .trial import TrialAnalysis

__all__ = ["write_trial_report", "course_study_section"]

KEY_ROWS = (("ship", "ship"), ("sea state", "sea"), ("theta_c (deg)", "theta_c_deg"),
            ("omega at theta_c (rad/s)", "omega_theta_c"), ("crossover (rad/s)", "crossover_rad_s"),
            ("phase margin (deg)", "phase_margin_deg"), ("helmsman lead (deg)", "helmsman_lead_deg"),
            ("crossover at least-lead frequency", "crossover_at_min_lead"),
            ("rms heading error (deg)", "rms_heading_deg"), ("rms rudder (deg)", "rms_rudder_deg"),
            ("mean coherence i-delta*", "coherence_mean"), ("remnant share of delta* power", "remnant_share"),
            ("VAF (multisine)", "vaf"))

ESTIMATOR_ROWS = (("estimator", "describing_function_method"), ("Welch segment (s)", "segment_s"),
                  ("segment chosen by", "segment_chosen_by"), ("segments averaged", "n_segments"),
                  ("equivalent averages", "n_averages"),
                  ("lowest resolvable frequency (rad/s)", "lowest_resolvable_rad_s"),
                  ("analysed band (rad/s)", "band_rad_s"), ("confidence", "confidence"))


def _interval(d: dict, key: str) -> str:
    v = d.get(key)
    return "" if not v else f" [{_fmt(v[0])}, {_fmt(v[1])}]"


def _estimator_table(d: dict) -> str:
    def cell(key):
        v = d.get(key)
        return f"{v[0]:.3f} - {v[1]:.3f}" if isinstance(v, list) and len(v) == 2 else _fmt(v)

    rows = "".join(f"<tr><th class='l'>{k}</th><td>{cell(v)}</td></tr>" for k, v in ESTIMATOR_ROWS)
    lin = d.get("linearity") or {}
    if lin:
        rows += (f"<tr><th class='l'>linearity test: nonlinear share</th>"
                 f"<td>{_fmt(lin.get('nonlinear_share'))} (flagged over "
                 f"{_fmt(lin.get('threshold'))})</td></tr>"
                 f"<tr><th class='l'>linearity test: distribution distance</th>"
                 f"<td>{_fmt(lin.get('distribution_distance'))} (flagged over "
                 f"{_fmt(lin.get('distance_threshold'))})</td></tr>")
    st = d.get("stationarity") or {}
    if st:
        rows += (f"<tr><th class='l'>stationarity: gain change, 2nd half - 1st</th>"
                 f"<td>{_fmt(st.get('drift_db'))} +- {_fmt(st.get('drift_se_db'))} dB over "
                 f"{st.get('n_bins')} frequencies (flagged beyond {_fmt(st.get('z'))} standard "
                 f"errors and {_fmt(st.get('min_drift_db'))} dB)</td></tr>")
    local = d.get("local_loop") or {}
    if d.get("loop_estimator") or local:
        order = {2: "quadratic", 3: "cubic"}.get(local.get("g_order"), "polynomial")
        how = (f"local {order} model of G_H at the crossover, {local.get('lines')} DFT lines"
               if d.get("loop_estimator") == "local" else "the describing function's bins")
        rows += (f"<tr><th class='l'>crossover, margin and lead from</th><td>{how}</td></tr>")
    if local:
        rows += (f"<tr><th class='l'>slope of |L| at the crossover</th>"
                 f"<td>{_fmt(local.get('loop_slope'))} (crossover model: -1; not identified "
                 "if flatter than -0.5)</td></tr>")
    if d.get("withheld"):
        rows += (f"<tr><th class='l'>withheld</th><td>crossover, margin and lead: "
                 f"{html.escape(d['withheld']['crossover_rad_s'])}</td></tr>")
    flags = ", ".join(d.get("flags") or []) or "none"
    return (f"<h2>estimate</h2><table>{rows}<tr><th class='l'>quality flags</th>"
            f"<td>{html.escape(flags)}</td></tr></table>")


def _fit_table(f: dict) -> str:
    """The McRuer fit's table: each parameter with its standard error, a lag the chosen
    model leaves out as "not in the model", one that ended on a bound of the search
    said so, without the Jacobian's figure (which is not a standard error there)."""
    fixed = MODELS.get(f["model"], {"TN": f["TN"]} if f["model"] == "TN fixed" else {})
    bound = set(f.get("at_bound") or ())
    delay = (f"{_fmt(f['tau_effective_s'])} &plusmn; {_fmt(f['tau_effective_std_s'])}"
             if f["tau_effective_s"] is not None and math.isfinite(f["tau_effective_s"]) else
             "withheld (the delay is on a bound of the search: see the total lag)")

    def cell(k, v):
        if k in fixed and f["model"] != "TN fixed":
            return "0 (not in the model)"
        if k in fixed:
            return f"{_fmt(v)} (fixed)"
        if k in bound:
            return f"{_fmt(0.0 if abs(v) < 1e-9 else v)} (on a bound of the search: no standard error)"
        return f"{_fmt(v)} &plusmn; {_fmt(f['std'][k])}"

    return ("<h2>McRuer fit</h2><table>" + "".join(
        f"<tr><th class='l'>{k}</th><td>{cell(k, v)}</td></tr>" for k, v in f["params"].items())
        + f"<tr><th class='l'>tau + TN (effective delay)</th><td>{delay}</td></tr>"
        f"<tr><th class='l'>tau + TI + TN (total lag)</th><td>{_fmt(f['total_lag_s'])}"
        f" &plusmn; {_fmt(f['total_lag_std_s'])}</td></tr>"
        f"<tr><th class='l'>model (by AIC)</th><td>{html.escape(f['model'])}</td></tr></table>")


def write_trial_report(a: TrialAnalysis, folder: Path) -> Path:
    """``folder/index.html`` with the trial's numbers, notes and four figures."""
    folder = Path(folder)
    figs = trial_figures(a, folder)
    d = a.to_dict(arrays=False)
    ci = {"crossover_rad_s": "crossover_ci_rad_s", "phase_margin_deg": "phase_margin_ci_deg",
          "helmsman_lead_deg": "helmsman_lead_ci_deg"}
    rows = "".join(f"<tr><th class='l'>{k}</th><td>{_fmt(d.get(v))}"
                   f"{_interval(d, ci[v]) if v in ci else ''}</td></tr>" for k, v in KEY_ROWS)
    sc = "".join(f"<tr><th class='l'>{html.escape(k)}</th><td>{_fmt(v)}</td></tr>"
                 for k, v in d["scores"].items())
    fit = _fit_table(d["mcruer_fit"]) if d.get("mcruer_fit") else ""
    notes = "".join(f"<li class='note'>{html.escape(n)}</li>" for n in d["notes"]) or "<li>none</li>"
    imgs = "".join(f"<h2>{html.escape(k)}</h2><img src='{p.name}' alt='{html.escape(k)}'>"
                   for k, p in figs.items())
    body = (f"<p>log: <code>{html.escape(a.key)}</code>, status {_fmt(d['status'])}</p>"
            f"<table>{rows}</table>{_estimator_table(d)}<h2>scores</h2><table>{sc}</table>{fit}"
            f"<h2>notes</h2><ul>{notes}</ul>{notes_html(a.experimenter_notes)}{imgs}")
    path = folder / "index.html"
    path.write_text(_page(f"Trial {d['trial']} ({d['participant']})", body), encoding="utf-8")
    return path


def course_study_section(analyses: list[TrialAnalysis], trial_pages: list[Path],
                         folder: Path) -> str:
    """HTML of the study page's course-keeping part; writes ``scores.png`` (and
    ``learning.png``) into ``folder``."""
    rows = [a.to_dict(arrays=False) for a in analyses]
    main = [r for a, r in zip(analyses, rows) if not a.spec.practice]
    scores_png = plot_study_scores([r for r in main or rows if r["rms_heading_deg"] is not None],
                                   folder / "scores.png")
    frame = pd.DataFrame(rows)
    curves = learning_curves(frame) if {"participant", "sequence"} <= set(frame) else pd.DataFrame()
    extra = ""
    if not curves.empty and len(curves.index) > 1:
        learning = plot_learning_curves(curves, folder / "learning.png")
        extra = f"<h2>learning curves</h2><img src='{learning.name}' alt='learning curves'>"
    cols = ("sequence", "trial", "ship", "theta_c_deg", "crossover_rad_s", "phase_margin_deg",
            "helmsman_lead_deg", "rms_heading_deg", "rms_rudder_deg", "coherence_mean", "flags")
    rated = [r for r in rows if r.get("tlx_raw") is not None or r.get("handling_rating") is not None]
    if rated:
        cols += ("tlx_raw", "handling_rating")
        ratings = plot_ratings(rated, folder / "ratings.png")
        extra += ("<h2>workload and handling ratings (NASA-TLX, Cooper-Harper style)</h2>"
                  f"<img src='{ratings.name}' alt='ratings against theta_c and scores'>")
    cells = []
    for r, page in zip(rows, trial_pages):
        link = f"<a href='{html.escape(os.path.relpath(page, folder))}'>{_fmt(r['participant'])}</a>"
        cells.append([link] + [", ".join(r.get(c) or ()) or "-" if c == "flags" else r.get(c)
                               for c in cols])
    return (f"<h2>scores against theta_c (Fig. 2.16)</h2><img src='{scores_png.name}' alt='scores'>"
            + study_statistics_section(analyses, folder) + extra
            + f"<h2>course-keeping trials ({len(rows)})</h2>"
            + table(["participant", *cols], cells, raw_first=True))


STUDY_CSV = {"conditions": "study_conditions.csv", "comparisons": "study_comparisons.csv",
             "describing_function": "study_describing_function.csv",
             "learning": "study_learning.csv", "inclusion": "study_inclusion.csv"}
"""The tidy tables the study page writes beside itself."""

_SHOWN = (("rms_heading_deg", "rms heading error (deg)"), ("crossover_rad_s", "crossover (rad/s)"),
          ("phase_margin_deg", "phase margin (deg)"), ("helmsman_lead_deg", "lead (deg)"),
          ("tlx_weighted", "NASA-TLX"), ("handling_rating", "handling"))


def _mean_ci(r) -> str:
    """``mean [lo, hi]`` rounded to the interval's precision (analysis.report.rounding),
    the interval in small print; a mean of one participant to 3 significant digits."""
    if r is None:
        return "-"
    if math.isnan(r["ci_lo"]):
        return f"{r['mean']:.3g}"
    mean, ci = with_interval(r["mean"], r["ci_lo"], r["ci_hi"])
    return f"{mean} <small>{ci}</small>"


def _slope_text(slope: dict) -> str:
    """The learning slope with its 95 % interval, rounded to it."""
    lo, hi = slope.get("ci_lo", float("nan")), slope.get("ci_hi", float("nan"))
    mean, ci = with_interval(slope["statistic"], lo, hi)
    return f"{mean} (95 % CI {ci[1:-1]})" if ci else mean


def _p_text(p: float) -> str:
    if not math.isfinite(p):
        return "-"
    return "< 0.001" if p < 0.001 else f"{p:.2g}" if p < 0.1 else f"{p:.2f}"


def study_statistics_section(analyses, folder: Path) -> str:
    """Per-condition statistics across participants (analysis.helmsman.study_stats):
    HTML tables and figures, and the tidy CSVs of STUDY_CSV in ``folder``."""
    from .study_figures import plot_condition_bode, plot_lead_against_need
    from .study_stats import (
        CONDITION,
        IMPRECISE_MEANING,
        compare_conditions,
        condition_table,
        describing_function_by_condition,
        excluded_text,
        inclusion_table,
        learning_table,
        participant_means,
        trial_rows,
    )

    rows = trial_rows(analyses)
    if rows.empty:
        return ""
    means = participant_means(rows)
    table_ = condition_table(means)
    tests = compare_conditions(means)
    dfc = describing_function_by_condition(analyses)
    learning, slope = learning_table(rows)
    inclusion = inclusion_table(rows)
    for key, frame in (("conditions", table_),
                       ("comparisons", pd.concat([tests, pd.DataFrame([slope])])),
                       ("describing_function", dfc), ("learning", learning),
                       ("inclusion", inclusion)):
        frame.to_csv(folder / STUDY_CSV[key], index=False)
    used = {tuple(r[k] for k in CONDITION): r for r in inclusion.to_dict("records")}
    conds = (table_[["ship", "sea", "instruments", "required_lead_deg"]].drop_duplicates()
             .itertuples(index=False))
    cells, order = [], []
    present = set(table_["measure"])
    shown_measures = [(m, label) for m, label in _SHOWN if m in present]
    for c in conds:
        order.append((c.ship, c.sea, c.instruments))
        sel = table_[(table_["ship"] == c.ship) & (table_["sea"] == c.sea)
                     & (table_["instruments"] == c.instruments)]
        by = {r["measure"]: r for _, r in sel.iterrows()}
        n = int(max(r["n_participants"] for r in by.values()))
        counts = used[(c.ship, c.sea, c.instruments)]
        left_out = excluded_text(counts)
        cells.append([html.escape(c.ship), html.escape(c.sea),
                      html.escape(c.instruments.replace("+", " + ")),
                      f"{c.required_lead_deg:.1f}", n,
                      f"{counts['used']} of {counts['trials']}"
                      + (f" <small>({counts['used_imprecise']} imprecise)</small>"
                         if counts.get("used_imprecise") else "")
                      + (f" <small>({html.escape(left_out)} left out)</small>" if left_out else "")]
                     + [_mean_ci(by.get(m)) for m, _ in shown_measures])
    html_ = ("<h2>per condition, across participants (mean [95 % CI])</h2>"
             + table(["ship", "sea", "instruments", "required lead (deg)", "participants",
                      "trials in the loop measures",
                      *(label for _, label in shown_measures)], cells, raw=True)
             + "<p>Crossover, phase margin and lead are from the trials the analysis could "
               "identify: trials flagged nonlinear, time-varying, too short, with the "
               "crossover outside the band or without a bounded interval are left out of "
               "them (their scores still count); <code>analyze --include-flagged FLAG</code> "
               f"lets a flag in. <em>Imprecise</em>: {html.escape(IMPRECISE_MEANING)}.</p>")
    shown = tests[tests["test"].notna()]
    if not shown.empty:
        html_ += ("<p>Conditions compared within participants (Friedman test; Wilcoxon "
                  "signed-rank for two conditions), over the participants who did all of "
                  "them:</p>" + table(["measure", "test", "conditions", "participants",
                                       "statistic", "p"],
                                      [[r.measure, r.test, r.k_conditions, r.n_participants,
                                        f"{r.statistic:.3g}", _p_text(r.p_value)]
                                       for r in shown.itertuples()]))
    if table_["measure"].eq("helmsman_lead_deg").any():
        lead = plot_lead_against_need(table_, folder / "lead_against_need.png")
        html_ += ("<h2>the helmsman's lead against the ship's need</h2>"
                  f"<img src='{lead.name}' alt='lead against required lead'>")
    if not dfc.empty:
        bode = plot_condition_bode(dfc, order, folder / "describing_function_by_condition.png")
        html_ += ("<h2>describing function per condition</h2><img "
                  f"src='{bode.name}' alt='Bode plot per condition'>")
    html_ += (f"<p>Learning: rms heading error changes by {_slope_text(slope)} deg "
              f"per trial in the session (least squares over {slope['n_trials']} trials, p = "
              f"{_p_text(slope['p_value'])}).</p><p>Tables as CSV: "
              + ", ".join(f"<a href='{n}'>{n}</a>" for n in STUDY_CSV.values()) + "</p>")
    return html_
