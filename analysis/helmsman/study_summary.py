"""The per-ship summary ``run`` and ``analyze`` end with in the terminal: per condition
(ship, sea, instruments; main trials that completed), the trials, how many entered the
loop measures and why the others did not, the mean and 95 % interval across
participants (each participant's trials averaged first, as on the study page:
analysis.helmsman.study_stats) of the rms heading error, crossover, phase margin and
helmsman lead, and the losses of control (analysis.helmsman.loss_of_control). Numbers
are rounded to their intervals (analysis.report.rounding)."""

from __future__ import annotations

from ..report.rounding import rounded, with_interval
from .study_stats import (
    CONDITION,
    IMPRECISE_MEANING,
    excluded_text,
    inclusion_table,
    summary,
    trial_rows,
)

__all__ = ["ship_summary_rows", "ship_summary_text"]

SHOWN = (("rms_heading_deg", "rms heading error (deg)", 2), ("crossover_rad_s", "crossover (rad/s)", 3),
         ("phase_margin_deg", "phase margin (deg)", 1), ("helmsman_lead_deg", "lead (deg)", 1))


def ship_summary_rows(analyses) -> list[dict]:
    """One dict per condition, in order of the ship's required lead: trials, ``loop_used``
    (``loop_imprecise`` of them flagged crossover_imprecise) and the reasons the others
    were left out (``excluded``, analysis.helmsman.study_stats'
    inclusion rule), losses of control, participants, and per measure its summary."""
    rows = trial_rows(analyses)
    if rows.empty:
        return []
    keys = [*CONDITION, "required_lead_deg"]
    inclusion = {tuple(r[k] for k in keys): r for r in inclusion_table(rows).to_dict("records")}
    out = []
    for cond, g in rows.groupby(keys, sort=False):
        counts = inclusion[cond]
        row = {**dict(zip(keys, cond)), "trials": len(g), "loop_used": counts["used"],
               "loop_imprecise": counts["used_imprecise"],
               "excluded": {k[len("excluded_"):]: n for k, n in counts.items()
                            if k.startswith("excluded_") and n},
               "excluded_text": excluded_text(counts),
               "lost_control": int(g["lost_control"].sum()),
               "participants": int(g["participant"].nunique())}
        for m, _, _ in SHOWN:
            row[m] = summary(g.groupby("participant")[m].mean().to_numpy(float))
        out.append(row)
    return sorted(out, key=lambda r: r["required_lead_deg"])


def _cell(s: dict, decimals: int) -> str:
    if not s["n_participants"]:
        return "-"
    mean, ci = with_interval(s["mean"], s["ci_lo"], s["ci_hi"], fallback_decimals=decimals)
    return f"{mean} {ci}".strip()


def ship_summary_text(analyses) -> str:
    """The summary as text ('' without main trials)."""
    rows = ship_summary_rows(analyses)
    if not rows:
        return ""
    head = ["ship", "sea", "need deg", "trials", "loop used", *(h for _, h, _ in SHOWN), "lost"]
    body = []
    for r in rows:
        used = (f"{r['loop_used']}" + (f", {r['loop_imprecise']} imprecise" if r["loop_imprecise"]
                                       else "")
                + (f" ({r['excluded_text']})" if r["excluded_text"] else ""))
        body.append([r["ship"], r["sea"], rounded(r["required_lead_deg"], 0), str(r["trials"]),
                     used, *(_cell(r[m], d) for m, _, d in SHOWN),
                     f"{r['lost_control']} of {r['trials']}"])
    widths = [max(len(x) for x in col) for col in zip(head, *body)]
    def line(cells):
        return "  ".join(cells).rstrip()
    lines = ["per ship (main trials; mean [95 % CI] over participants, each participant's "
             "trials averaged first; loop measures from the trials used):",
             line(h.ljust(w) for h, w in zip(head, widths))]
    lines += [line(c.ljust(w) for c, w in zip(b, widths)) for b in body]
    lines.append("lost: control lost (running 60-s rms heading error over 15 deg). "
                 "need: the lead the ship needs, -theta_c.")
    if any(r["loop_imprecise"] for r in rows):
        lines.append(f"imprecise: {IMPRECISE_MEANING}.")
    return "\n".join(lines)
