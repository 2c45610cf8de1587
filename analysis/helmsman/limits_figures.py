"""Figures of the limits study: the simulated difficulty chart beside the theta_c chart
of Fig. 2.19, the scores against the required lead per L/V (the form of
Figs. 2.16-2.18), and the identified crossover against omega_theta_c."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..report.plotting import pyplot, save_figure
from .chart import difficulty_grid, draw_lead_contours

__all__ = ["plot_limits_chart", "plot_limits_scores", "plot_limits_crossover", "STYLE_LABEL"]

STYLE_LABEL = {"linear": "linear (McRuer, human-limited)", "bangbang": "bang-bang",
               "bangbang_deadzone": "bang-bang with dead zone"}
_LINE = {"linear": "-", "bangbang": "--", "bangbang_deadzone": ":"}


def _edges(values: np.ndarray, log: bool) -> np.ndarray:
    v = np.log(values) if log else np.asarray(values, float)
    mid = (v[1:] + v[:-1]) / 2
    e = np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]]) \
        if len(v) > 1 else np.array([v[0] - 0.5, v[0] + 0.5])
    return np.exp(e) if log else e


def plot_limits_chart(ships: pd.DataFrame, path: Path | None, sea: str, grid_cells: bool = True):
    """theta_c chart (left) and the lost fraction of each style on the same plane: as
    grid cells for the chart's ship family, else as one labelled marker per ship (whose
    own required lead can differ from the family's contours)."""
    s = ships[ships["sea"] == sea]
    lv = np.sort(s["L_over_V_group_s"].unique())
    wd = np.sort(s["loop_width_deg"].unique())
    styles = list(dict.fromkeys(s["style"]))
    if grid_cells:
        x_edges, y_edges = _edges(lv, True), _edges(wd, False)
        y_edges[0] = max(y_edges[0], 0.25)
        ticks = list(lv)
    else:
        x_edges = np.array([lv.min() / 1.6, lv.max() * 1.6])
        y_edges = np.array([0.25, wd.max() * 1.15])
        ticks = [t for t in (2, 3, 5, 10, 20, 30, 50, 80, 120) if x_edges[0] <= t <= x_edges[-1]]
    grid = difficulty_grid(L_over_V=np.logspace(np.log10(x_edges[0]), np.log10(x_edges[-1]), 50),
                           widths=np.linspace(y_edges[0], y_edges[-1], 40))
    plt = pyplot()
    fig, axes = plt.subplots(1, 1 + len(styles), figsize=(4.6 * (1 + len(styles)) + 1, 4.8),
                             dpi=110, sharey=True, layout="constrained")
    draw_lead_contours(axes[0], grid)
    axes[0].set_title("required lead -theta_c (Fig. 2.19)\nshading < 20, 20-30, 30-40, > 40 deg",
                      fontsize=9)
    mesh = None
    for ax, style in zip(axes[1:], styles):
        st = s[s["style"] == style]
        if grid_cells:
            t = st.pivot(index="loop_width_deg", columns="L_over_V_group_s",
                         values="lost_fraction").reindex(index=wd, columns=lv)
            mesh = ax.pcolormesh(x_edges, y_edges, t.to_numpy() * 100,
                                 cmap="Reds", vmin=0, vmax=100, shading="flat")
            for (w, x), v in np.ndenumerate(t.to_numpy()):
                ax.text(lv[x], wd[w], f"{v * 100:.0f}", ha="center", va="center", fontsize=7,
                        color="white" if v > 0.6 else "black")
        else:
            mesh = ax.scatter(st["L_over_V_group_s"], st["loop_width_deg"], c=st["lost_fraction"] * 100,
                              cmap="Reds", vmin=0, vmax=100, s=120, edgecolors="k", zorder=3)
            for r in st.itertuples():
                ax.annotate(f"{r.ship}: {r.lost_fraction * 100:.0f} % lost\n"
                            f"(needs {r.required_lead_deg:.0f} deg)", (r.L_over_V_group_s, r.loop_width_deg),
                            xytext=(8, -4), textcoords="offset points", fontsize=7)
        draw_lead_contours(ax, grid, shade=False)
        ax.set_title(f"simulated: trials with control lost (%)\n{STYLE_LABEL.get(style, style)}",
                     fontsize=9)
        ax.set_ylabel("")
    for ax in axes:
        ax.set_xlim(x_edges[0], x_edges[-1])
        ax.set_ylim(y_edges[0], y_edges[-1])
        ax.set_xticks(ticks, [f"{v:.3g}" for v in ticks])
        ax.set_xticks([], minor=True)
    if mesh is not None:
        fig.colorbar(mesh, ax=list(axes[1:]), label="control lost (% of the population)",
                     shrink=0.9)
    family = "" if grid_cells else " of the chart family; each ship's own need is labelled"
    fig.suptitle(f"Allowable limits by simulation, sea '{sea}'; lines: required lead 20, 30, 40 deg"
                 f"{family} (T2' = 0.35, T3' = 0.60, TE = 2.5 s)", fontsize=10)
    return save_figure(fig, path)


def plot_limits_scores(ships: pd.DataFrame, path: Path | None, sea: str):
    """rms heading error, rms rudder and lost fraction against the required lead, one
    line per L/V and style (median, bars from the first to the third quartile)."""
    s = ships[ships["sea"] == sea]
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), dpi=110)
    lvs = np.sort(s["L_over_V_group_s"].unique())
    colours = plt.get_cmap("viridis")(np.linspace(0, 0.85, len(lvs)))
    for (lv, style), g in s.groupby(["L_over_V_group_s", "style"], sort=False):
        g = g.sort_values("required_lead_deg")
        c = colours[int(np.flatnonzero(lvs == lv)[0])]
        x = g["required_lead_deg"]
        label = f"L/V {lv:g} s, {style}"
        for ax, col in zip(axes[:2], ("rms_heading_deg", "rms_rudder_deg")):
            med = g[f"{col}_median"]
            err = [med - g[f"{col}_q25"], g[f"{col}_q75"] - med]
            ax.errorbar(x, med, yerr=err, color=c, ls=_LINE.get(style, "-"), marker="o", ms=3,
                        capsize=2, label=label)
        axes[2].plot(x, g["lost_fraction"] * 100, color=c, ls=_LINE.get(style, "-"), marker="o",
                     ms=3, label=label)
    axes[0].set_yscale("log")
    axes[0].set_ylabel("rms heading error (deg, log)")
    axes[1].set_ylabel("rms rudder (deg)")
    axes[2].set_ylabel("trials with control lost (%)")
    axes[2].set_ylim(-3, 103)
    for ax in axes:
        ax.set_xlabel("required lead -theta_c (deg)")
        ax.axvline(30, color="0.4", lw=0.8, ls="-.")
        ax.grid(True, alpha=0.3)
    axes[2].text(30.5, 3, "30 deg: the lead\na person gives", fontsize=7, color="0.3")
    axes[2].legend(fontsize=7, loc="upper left", ncol=1)
    fig.suptitle(f"Scores against the phase to be compensated (form of Figs. 2.16-2.18), sea "
                 f"'{sea}': median over the population, bars quartiles; solid linear, dashed "
                 "bang-bang", fontsize=10)
    return save_figure(fig, path, rect=(0, 0, 1, 0.95))


def plot_limits_crossover(checked: list[dict], path: Path | None = None):
    """Identified crossover against the ship's omega_theta_c (claim 3)."""
    rows = [r for r in checked if r.get("identified_crossover_radps") is not None]
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.6, 5), dpi=110)
    allw = [r["omega_theta_c_radps"] for r in checked] or [0.05, 0.5]
    lo, hi = min(allw) * 0.6, max(allw) * 1.6
    w = np.array([lo, hi])
    ax.fill_between(w, w * 0.7, w * 1.3, color="0.9", label="+-30 %")
    ax.plot(w, w, "k-", lw=0.8, label="omega_c = omega_theta_c")
    ax.plot([r["omega_theta_c_radps"] for r in rows], [r["identified_crossover_radps"] for r in rows],
            "o", color="tab:blue", label=f"identified (2.6), {len(rows)} trials")
    for r in rows:
        ax.annotate(r["ship"], (r["omega_theta_c_radps"], r["identified_crossover_radps"]),
                    xytext=(3, 3), textcoords="offset points", fontsize=6)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ticks = [t for t in (0.02, 0.03, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0) if lo <= t <= hi]
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_ticks(ticks, [f"{t:g}" for t in ticks])
        axis.set_ticks([], minor=True)
    ax.set_xlabel("ship + gear: frequency of least lag omega_theta_c (rad/s)")
    ax.set_ylabel("identified crossover omega_c (rad/s)")
    ax.set_title("Where the virtual helmsmen cross over (Figs. 2.10-2.15)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    return save_figure(fig, path)
