"""HTML for DP trials: one page per trial, and the DP section of a study page
(every DP trial, and the allocators compared)."""

from __future__ import annotations

import html
import os
from pathlib import Path

from ..report.html import fmt, page, table
from ..report.notes import notes_html
from .figures import dp_trial_figures, plot_allocator_comparison
from .trial import DP_METRICS, DPTrialAnalysis, allocator_table

__all__ = ["write_dp_trial_report", "dp_study_section"]

LABELS = {"rms_position_m": "rms position offset (m)", "max_position_m": "largest position offset (m)",
          "rms_heading_deg": "rms heading offset (deg)", "max_heading_deg": "largest heading offset (deg)",
          "rms_force_error_N": "rms force error |tau_cmd - tau_act| in X-Y (N)",
          "rms_moment_error_Nm": "rms moment error (N m)",
          "thrust_cost": "J = integral ||T_ex|| dt (25), commanded (allocator units x s, not joules)",
          "thrust_cost_actual": "J at the actual thrusts", "slew_limit_s": "time at slew limit, mean over thrusters (s)",
          "azimuth_reversals": "azimuth reversals (all thrusters)",
          "infeasible_s": "time the sectors could not be met (s)", "analysed_s": "analysed time (s)"}


def write_dp_trial_report(a: DPTrialAnalysis, folder: Path) -> Path:
    """``folder/index.html`` with the DP trial's metrics, per-thruster table and figures."""
    folder = Path(folder)
    figs = dp_trial_figures(a, folder)
    d = a.to_dict()
    head = [("vessel", d["vessel"]), ("allocator", d["allocator"]), ("weather", d["weather"]),
            ("commander", d["commander"])]
    rows = head + [(LABELS.get(k, k), d.get(k)) for k in list(DP_METRICS) + ["analysed_s"]]
    per = a.thrusters
    notes = "".join(f"<li class='note'>{html.escape(n)}</li>" for n in d["notes"]) or "<li>none</li>"
    imgs = "".join(f"<h2>{html.escape(k)}</h2><img src='{p.name}' alt='{html.escape(k)}'>"
                   for k, p in figs.items())
    body = (f"<p>log: <code>{html.escape(a.key)}</code>, status {fmt(d['status'])}</p>"
            + table(["", "value"], rows) + "<h2>thrusters</h2>"
            + table(list(per.columns), per.itertuples(index=False))
            + f"<h2>notes</h2><ul>{notes}</ul>{notes_html(a.experimenter_notes)}{imgs}")
    path = folder / "index.html"
    path.write_text(page(f"DP trial {d['trial']} ({d['participant']})", body), encoding="utf-8")
    return path


def dp_study_section(analyses: list[DPTrialAnalysis], pages: list[Path], folder: Path) -> str:
    """HTML of the study page's DP part; writes ``allocators.png`` into ``folder``."""
    if not analyses:
        return ""
    cols = ("sequence", "trial", "allocator", "weather", "rms_position_m", "rms_heading_deg",
            "thrust_cost", "slew_limit_s", "azimuth_reversals", "rms_force_error_N")
    rows = []
    for a, p in zip(analyses, pages):
        d = a.to_dict()
        link = f"<a href='{html.escape(os.path.relpath(p, folder))}'>{fmt(d['participant'])}</a>"
        rows.append([link] + [d.get(c) for c in cols])
    out = (f"<h2>DP trials ({len(analyses)})</h2>"
           + table(["participant", *cols], rows, raw_first=True))
    comp = allocator_table(analyses)
    if not comp.empty:
        fig_path = plot_allocator_comparison(comp, folder / "allocators.png")
        show = ["allocator", "weather", "trials"] + [f"{m}_mean" for m in
                                                      ("rms_position_m", "rms_heading_deg", "thrust_cost",
                                                       "slew_limit_s", "azimuth_reversals")]
        out += ("<h2>allocators compared (main trials, mean over trials)</h2>"
                + table(show, comp[show].itertuples(index=False))
                + f"<img src='{fig_path.name}' alt='allocators compared'>")
    return out
