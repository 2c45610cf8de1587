"""Figures of the study-level statistics (analysis.helmsman.study_stats): the
describing function per condition with its spread across participants, and the
helmsman's lead against the lead the ship needs with the ~30 deg human limit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..report.plotting import pyplot, save_figure
from .study_stats import CONDITION, HUMAN_LEAD_LIMIT_DEG

__all__ = ["plot_condition_bode", "plot_lead_against_need"]


def _label(row) -> str:
    return f"{row['ship']} / {row['sea']}" + ("" if row["instruments"] == "all"
                                              else f" / {row['instruments']}")


def plot_condition_bode(dfc: pd.DataFrame, order: list[tuple], path: Path | None = None):
    """One Bode plot (gain over phase) per condition, in ``order``: the mean G_H across
    participants and its 95 % CI band."""
    plt = pyplot()
    k = max(len(order), 1)
    width, height = 3.4 * k + 1, 6.0
    fig, ax = plt.subplots(2, k, figsize=(width, height), dpi=100, squeeze=False,
                           sharex="col", sharey="row")
    # fixed margins (inches: labels left, titles on top) instead of a layout pass, which
    # took 1 of the 1.4 s this figure costs on a 100-trial study page
    fig.subplots_adjust(left=0.85 / width, right=1 - 0.15 / width, bottom=0.6 / height,
                        top=1 - 1.05 / height, wspace=0.25 / ((width - 1.0) / k - 0.25),
                        hspace=0.25 / ((height - 1.65) / 2 - 0.25))
    fig._shiphandling_fixed_layout = True
    for j, cond in enumerate(order):
        g = dfc[(dfc[list(CONDITION)].apply(tuple, axis=1)) == cond]
        if g.empty:
            continue
        w = g["omega"].to_numpy()
        for i, (mean, lo, hi) in enumerate((("gain_db", "gain_ci_lo", "gain_ci_hi"),
                                            ("phase_deg", "phase_ci_lo", "phase_ci_hi"))):
            axis = ax[i, j]
            axis.fill_between(w, g[lo], g[hi], color="tab:blue", alpha=0.2,
                              label="95 % CI across participants")
            axis.semilogx(w, g[mean], color="tab:blue", lw=1.5, label="mean G_H")
            axis.grid(True, which="both", alpha=0.3)
        n = int(g["n_participants"].max())
        ax[0, j].set_title(f"{_label(g.iloc[0])}\n{n} participant{'s' if n != 1 else ''}",
                           fontsize=9)
        ax[1, j].set_xlabel("omega (rad/s)")
    ax[0, 0].set_ylabel("gain (dB, rad/rad)")
    ax[1, 0].set_ylabel("phase (deg, + = lead)")
    ax[0, 0].legend(fontsize=7, loc="upper left")
    fig.suptitle("helmsman describing function per condition (2.6)", fontsize=10,
                 y=1 - 0.2 / height)
    return save_figure(fig, path)


def plot_lead_against_need(table: pd.DataFrame, path: Path | None = None):
    """Per condition: the helmsman's lead at crossover (mean, 95 % CI) against the ship's
    required lead -theta_c, with the line lead = need and the ~30 deg human limit."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.8), dpi=100)
    lead = table[table["measure"] == "helmsman_lead_deg"]
    x = lead["required_lead_deg"].to_numpy()
    y = lead["mean"].to_numpy()
    err = np.vstack([y - lead["ci_lo"].to_numpy(), lead["ci_hi"].to_numpy() - y])
    ax.errorbar(x, y, yerr=np.nan_to_num(err), fmt="o", color="tab:blue", capsize=4,
                label="helmsman's lead at crossover (mean, 95 % CI)")
    for _, r in lead.iterrows():
        ax.annotate(r["ship"], (r["required_lead_deg"], r["mean"]), textcoords="offset points",
                    xytext=(6, -10), fontsize=8)
    top = max([HUMAN_LEAD_LIMIT_DEG * 2] + list(np.nan_to_num(y) + 10) + list(x + 10))
    lo = min([0.0] + list(x - 5))
    ax.plot([lo, top], [lo, top], "k:", lw=1, label="lead = the ship's need")
    ax.axhline(HUMAN_LEAD_LIMIT_DEG, color="tab:red", lw=1.2,
               label=f"~{HUMAN_LEAD_LIMIT_DEG:.0f} deg: what a helmsman supplies (ch. 2.6 (2))")
    ax.set_xlabel("lead the ship needs, -theta_c (deg)")
    ax.set_ylabel("helmsman's phase lead (deg)")
    ax.set_xlim(lo, top)
    ax.set_ylim(min(0.0, float(np.nanmin(y)) - 5 if y.size else 0.0), top)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title("the helmsman's lead against the ship's need", fontsize=10)
    return save_figure(fig, path)
