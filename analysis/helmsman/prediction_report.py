"""The page of ``study predict``: the prediction on the target ship, the participants'
models and the leave-one-ship-out cross-validation (table and figure)."""

from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np
import pandas as pd

from ..report.html import page, table
from ..report.jsonsafe import json_safe
from ..report.plotting import pyplot, save_figure
from ..report.rounding import interval_text
from .flags import PREDICTION_FLAGS

__all__ = ["write_prediction_page", "plot_cross_validation"]

_LABELS = {"crossover_rad_s": ("crossover", "rad/s"), "phase_margin_deg": ("phase margin", "deg"),
           "helmsman_lead_deg": ("helmsman lead", "deg"), "rms_heading_deg": ("rms heading error", "deg")}


def _cell(mid, lo, hi, digits=2) -> str:
    if mid is None or not np.isfinite(mid):
        return "-"
    return interval_text(mid, lo, hi, digits)


def plot_cross_validation(rows: list[dict], path: Path | None):
    """Predicted (median and 95 % interval) against measured, one panel per measure,
    one colour per participant; the line is prediction = measurement."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 2, figsize=(9.0, 7.6), dpi=100)
    df = pd.DataFrame([r for r in rows if r.get("measure") in _LABELS and r.get("error") is not None])
    people = sorted(df["participant"].unique()) if len(df) else []
    cmap = plt.get_cmap("tab10")
    for ax, (name, (label, unit)) in zip(axes.ravel(), _LABELS.items()):
        d = df[df["measure"] == name] if len(df) else df
        for k, who in enumerate(people):
            s = d[d["participant"] == who]
            if not len(s):
                continue
            ax.errorbar(s["measured"], s["predicted"],
                        yerr=[s["predicted"] - s["predicted_lo"], s["predicted_hi"] - s["predicted"]],
                        fmt="o", ms=5, capsize=3, color=cmap(k % 10), label=who)
        if len(d):
            lo = float(min(d["measured"].min(), d["predicted_lo"].min()))
            hi = float(max(d["measured"].max(), d["predicted_hi"].max()))
            pad = 0.05 * (hi - lo or 1.0)
            ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], color="0.5", lw=1, zorder=0)
        if name == "rms_heading_deg":         # kept trials near 1 deg, lost ones near 20
            from matplotlib.ticker import FormatStrFormatter, LogLocator

            ax.set_xscale("log")
            ax.set_yscale("log")
            for axis in (ax.xaxis, ax.yaxis):
                axis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))
                axis.set_major_formatter(FormatStrFormatter("%g"))
                axis.set_minor_formatter(FormatStrFormatter(""))
        ax.set_xlabel(f"measured {label} ({unit})")
        ax.set_ylabel(f"predicted ({unit})")
        ax.set_title(label)
        ax.grid(alpha=0.3)
    if people:
        axes[0, 0].legend(fontsize=8, loc="upper left")
    fig.suptitle("Leave-one-ship-out: each trial predicted from the participant's other ships")
    return save_figure(fig, path, rect=(0, 0, 1, 0.96))


def _model_rows(models) -> list[list]:
    out = []
    for who, m in models.items():
        if not m.predictable:
            out.append([who, len(m.trials), 0, "-", "-", "-", "-", "-", "not predictable: " + m.reason])
            continue
        sd = float(np.hypot(m.crossover_scale_se_log, m.crossover_scale_between_log))
        out.append([who, len(m.trials), len(m.used),
                    _cell(m.crossover_scale, m.crossover_scale * np.exp(-1.96 * sd),
                          m.crossover_scale * np.exp(1.96 * sd)),
                    _cell(m.margin_deg[1], m.margin_deg[0], m.margin_deg[2]),
                    _cell(m.lead_max_deg[1], m.lead_max_deg[0], m.lead_max_deg[2])
                    + ("" if m.lead_limit_observed else " (limit not reached)"),
                    f"{m.own_lag_s:.2f}", f"{m.remnant_rms_deg:.2f}",
                    "remnant uncertain (corner below 1 rad/s)" if m.remnant_uncertain else ""])
    return out


def _prediction_rows(sp) -> list[list]:
    rows = []
    for p in sp.predictions:
        v = p.values
        rows.append([p.participant] + [_cell(*v[k]) for k in _LABELS]
                    + [_cell(*p.p_lost), ", ".join(p.flags) or "-"])
    pc = sp.per_condition
    rows.append(["<b>mean over participants</b>"] + [_cell(*pc[k])
                                                     for k in _LABELS]
                + [_cell(pc["p_lost"][0], pc["p_lost"][1], pc["p_lost"][2]), ""])
    return rows


def _cv_summary_rows(summary) -> list[list]:
    out = []
    for s in summary:
        if s["measure"] == "lost_control":
            out.append(["lost control (P against 0/1)", s["n"], f"{s['bias']:+.2f}",
                        f"{s['rms_error']:.2f} (Brier score {s['rms_error'] ** 2:.3f})",
                        f"{s['largest_error']:.2f}", "-", "-"])
            continue
        label, _ = _LABELS[s["measure"]]
        u = s["unit"]
        f = (lambda x: "-" if x is None else f"{x:+.1f} {u}")
        g = (lambda x: "-" if x is None else f"{x:.1f} {u}")
        cov = "-" if s["coverage"] is None else f"{100 * s['coverage']:.0f} %"
        out.append([label, s["n"], f(s["bias"]), g(s["rms_error"]), g(s["largest_error"]),
                    f"{s['within_target']} of {s['n']} (target {s['target']:g} {u})", cov])
    return out


def _cv_rows(rows) -> list[list]:
    out = []
    for r in rows:
        if r["measure"] is None:
            out.append([r["participant"], r["ship"], "all", "-", "-", "-",
                        "not predicted: " + r["reason"]])
            continue
        if r["measure"] not in _LABELS:
            continue
        label, unit = _LABELS[r["measure"]]
        d = 3 if r["measure"] == "crossover_rad_s" else 2
        meas = "-" if r["error"] is None else f"{r['measured']:.{d}f}"
        err = ("-" if r["error"] is None else
               f"{100 * r['error']:+.1f} %" if r["measure"] in ("crossover_rad_s", "rms_heading_deg")
               else f"{r['error']:+.1f} deg")
        out.append([r["participant"], r["ship"], f"{label} ({unit})",
                    _cell(r["predicted"], r["predicted_lo"], r["predicted_hi"], d), meas, err,
                    r["reason"] or r["flags"] or ""])
    return out


def write_prediction_page(sp, folder: Path) -> Path:
    """``folder``/index.html, prediction.json and cross_validation.csv, and the figure."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    fig = plot_cross_validation(sp.cv_rows, folder / "cross_validation.png")
    (folder / "prediction.json").write_text(json.dumps(json_safe(sp.to_dict()), indent=1))
    pd.DataFrame(sp.cv_rows).to_csv(folder / "cross_validation.csv", index=False)
    c = sp.condition
    flags = "".join(f"<li><b>{k}</b>: {html.escape(v)}</li>" for k, v in PREDICTION_FLAGS.items())
    body = (
        f"<p>Study <code>{html.escape(str(sp.study))}</code>: each participant's operator model "
        f"(fitted to their main trials) on <b>{html.escape(c.ship.name)}</b> in "
        f"<b>{html.escape(c.sea.name)}</b>, {c.duration_s:g}-s trials ({c.run_in_s:g} s run-in), "
        f"{sp.draws} virtual trials each: median [95 % interval] over draws of the model's "
        "parameters, sea and remnant (docs/prediction.md). Crossover, margin and lead are "
        "those the adapted operator puts into the loop; rms heading error and loss of "
        "control come from the simulated trials.</p>"
        + table(["participant", "crossover (rad/s)", "phase margin (deg)", "lead (deg)",
                 "rms heading error (deg)", "P(lost control)", "flags"],
                _prediction_rows(sp), raw_first=True)
        + f"<ul class='note'>{flags}</ul>"
        "<h2>Cross-validation (leave one ship out)</h2>"
        "<p>Every trial predicted from the same participant's trials on the other ships, and "
        "compared with what the trial measured. Errors are prediction minus measurement "
        "(relative for crossover and rms heading error). Coverage: the share of "
        "measurements within the prediction's 95 % interval widened by the measurement's "
        "own interval.</p>"
        + table(["measure", "trials", "mean error", "rms error", "largest |error|",
                 "within target", "coverage"], _cv_summary_rows(sp.cv_summary))
        + f"<p><img src='{Path(fig).name}' alt='cross-validation'></p>"
        + "<div class='wide'>" + table(["participant", "held-out ship", "measure", "predicted",
                                        "measured", "error", "note"], _cv_rows(sp.cv_rows))
        + "</div><h2>Participant models</h2>"
        "<p>Crossover placement s (omega_c = s omega_theta_c), margin aimed at and largest "
        "lead (lead = min(need + margin, largest lead), ch. 2.3.2), own lag (tau + TI + TN of "
        "the McRuer fits) and remnant rms: estimate [95 % interval].</p>"
        + table(["participant", "trials", "used", "crossover placement s", "margin aimed (deg)",
                 "largest lead (deg)", "own lag (s)", "remnant (deg rms)", "note"],
                _model_rows(sp.models))
        + ("<h2>Trials not analysed</h2><ul>" + "".join(f"<li>{html.escape(p)}</li>" for p in sp.problems)
           + "</ul>" if sp.problems else "")
        + "<p>Files: <a href='prediction.json'>prediction.json</a>, "
        "<a href='cross_validation.csv'>cross_validation.csv</a>.</p>")
    out = folder / "index.html"
    out.write_text(page(f"Prediction: {c.ship.name} in {c.sea.name}", body))
    return out
