"""The per-ship summary ``run`` and ``analyze`` end with in the terminal: per condition
(ship, sea, instruments; main trials that completed), the trials, how many entered the
loop measures and why the others did not, the mean and 95 % interval across
participants (each participant's trials averaged first, as on the study page:
analysis.helmsman.study_stats) of the rms heading error, crossover, phase margin and
helmsman lead, and the losses of control (analysis.helmsman.loss_of_control). Numbers
are rounded to their intervals (analysis.report.rounding)."""

from __future__ import annotations

import math

import numpy as np

from ..report.rounding import rounded, with_interval
from .study_stats import _condition, _counted, _summary

__all__ = ["ship_summary_rows", "ship_summary_text"]

LOOP = ("crossover_rad_s", "phase_margin_deg", "helmsman_lead_deg")
SHOWN = (("rms_heading_deg", "rms heading error (deg)", 2), ("crossover_rad_s", "crossover (rad/s)", 3),
         ("phase_margin_deg", "phase margin (deg)", 1), ("helmsman_lead_deg", "lead (deg)", 1))


def _excluded_because(d: dict) -> str | None:
    if d.get("withheld"):
        return "withheld"
    if d.get("crossover_rad_s") is None or not math.isfinite(d["crossover_rad_s"]):
        return "no crossover"
    return None


def ship_summary_rows(analyses) -> list[dict]:
    """One dict per condition, in order of the ship's required lead."""
    per: dict[tuple, list[dict]] = {}
    for a in filter(_counted, analyses):
        per.setdefault(_condition(a), []).append(a.to_dict(arrays=False))
    rows = []
    for (ship, sea, instruments), trials in per.items():
        why = [_excluded_because(d) for d in trials]
        row = {"ship": ship, "sea": sea, "instruments": instruments,
               "required_lead_deg": -trials[0]["theta_c_deg"], "trials": len(trials),
               "loop_used": sum(w is None for w in why),
               "withheld": why.count("withheld"), "no_crossover": why.count("no crossover"),
               "lost_control": sum(bool(d["scores"].get("lost_control")) for d in trials),
               "participants": len({d["participant"] for d in trials})}
        for m, _, _ in SHOWN:
            by_person: dict[str, list[float]] = {}
            for d, w in zip(trials, why):
                v = d.get(m)
                if v is not None and (m not in LOOP or w is None) and math.isfinite(v):
                    by_person.setdefault(d["participant"], []).append(v)
            row[m] = _summary(np.array([np.mean(v) for v in by_person.values()], float))
        rows.append(row)
    return sorted(rows, key=lambda r: r["required_lead_deg"])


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
        out = [r["withheld"] and f"{r['withheld']} withheld",
               r["no_crossover"] and f"{r['no_crossover']} no crossover"]
        used = f"{r['loop_used']}" + (f" ({', '.join(o for o in out if o)})" if any(out) else "")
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
    return "\n".join(lines)
