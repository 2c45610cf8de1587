"""The difficulty chart of Fig. 2.19: phase compensation angle over L/V and loop width.

For chosen T2', T3' and TE (defaults 0.35, 0.60, 2.5 s, as Fig. 2.19), each loop
width is mapped to K' and T1' by the E-series relation of Table 4.1 (T1' = 2 K',
K' interpolated in log-log between the tabulated widths 5-25 deg and extrapolated
along the end slopes), and theta_c is computed for every L/V (sim.frequency). The
phase depends on T1 only (not on |K|), so only T1'(width) matters for the chart.
Contours are drawn where the required lead -theta_c is 20, 30 and 40 deg.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shiphandling.sim.frequency import phase_compensation
from shiphandling.sim.ship import ShipParams, loop_width
from shiphandling.sim.units import DEG

from ..report.plotting import pyplot, save_figure

__all__ = ["TABLE_4_1", "k_nd_for_width", "ChartGrid", "difficulty_grid", "plot_chart",
           "draw_lead_contours", "LEAD_LEVELS"]

TABLE_4_1 = {"width_deg": (5, 10, 15, 20, 25), "K_nd": (-2.24, -1.30, -0.93, -0.73, -0.60),
             "T1_nd": (-4.48, -2.60, -1.86, -1.45, -1.20)}


def k_nd_for_width(width_deg: float) -> float:
    """K' of the E-series relation at loop width ``width_deg`` (log-log interpolation)."""
    lw = np.log(TABLE_4_1["width_deg"])
    lk = np.log(-np.asarray(TABLE_4_1["K_nd"]))
    x = np.log(width_deg)
    if x <= lw[0]:
        slope = (lk[1] - lk[0]) / (lw[1] - lw[0])
        return -float(np.exp(lk[0] + slope * (x - lw[0])))
    if x >= lw[-1]:
        slope = (lk[-1] - lk[-2]) / (lw[-1] - lw[-2])
        return -float(np.exp(lk[-1] + slope * (x - lw[-1])))
    return -float(np.exp(np.interp(x, lw, lk)))


@dataclass(frozen=True)
class ChartGrid:
    L_over_V: np.ndarray
    width_deg: np.ndarray
    theta_c_deg: np.ndarray   # (widths, L/V)
    T2_nd: float
    T3_nd: float
    TE: float


def difficulty_grid(T2_nd: float = 0.35, T3_nd: float = 0.60, TE: float = 2.5,
                    L_over_V=None, widths=None) -> ChartGrid:
    """theta_c (deg) on a grid of L/V (s) and loop width (deg)."""
    if not (T2_nd > 0 and T3_nd >= 0 and TE >= 0):
        raise ValueError(f"need T2' > 0, T3' >= 0, TE >= 0 s; got {T2_nd}, {T3_nd}, {TE}")
    lv = np.logspace(np.log10(2), np.log10(80), 60) if L_over_V is None else np.asarray(L_over_V)
    wd = np.linspace(0.5, 30, 40) if widths is None else np.asarray(widths)
    th = np.empty((wd.size, lv.size))
    for a, width in enumerate(wd):
        K = k_nd_for_width(width)
        for b, r in enumerate(lv):
            ship = ShipParams.from_nondimensional("chart", K_nd=K, T1_nd=2 * K, T2_nd=T2_nd,
                                                  T3_nd=T3_nd, alpha_nd_deg=0.0, L_over_V=r,
                                                  TE=TE, rate_max=3 * DEG)
            th[a, b] = phase_compensation(ship, n=400).theta_c / DEG
    return ChartGrid(lv, wd, th, T2_nd, T3_nd, TE)


LEAD_LEVELS = (20, 30, 40)
"""deg: the chart's contours of the required lead -theta_c (Fig. 2.19)."""


def draw_lead_contours(ax, grid: ChartGrid, shade: bool = True) -> None:
    """The required lead -theta_c of ``grid`` on ``ax`` (log L/V axis): shaded bands
    below 20, 20-30, 30-40 and above 40 deg, and labelled contour lines."""
    lead = -grid.theta_c_deg
    if shade:
        ax.contourf(grid.L_over_V, grid.width_deg, lead, levels=[-90, *LEAD_LEVELS, 90],
                    colors=["#e8f4e8", "#fff3c4", "#ffd9a8", "#f4b6b6"])
    cs = ax.contour(grid.L_over_V, grid.width_deg, lead, levels=list(LEAD_LEVELS), colors="k",
                    linewidths=1.2)
    ax.clabel(cs, fmt=lambda v: f"-theta_c = {v:.0f} deg", fontsize=8)
    ax.set_xscale("log")
    ticks = [t for t in (2, 3, 5, 10, 20, 30, 50, 80) if grid.L_over_V[0] <= t <= grid.L_over_V[-1]]
    ax.set_xticks(ticks, [str(t) for t in ticks])
    ax.set_xticks([], minor=True)
    ax.set_xlabel("L/V (s)")
    ax.set_ylabel("loop width 2 delta_c (deg)")


def plot_chart(grid: ChartGrid, path: Path | None = None, ships: list[ShipParams] = (), highlight=()):
    fig, ax = pyplot().subplots(figsize=(9.5, 5.5), dpi=110)
    draw_lead_contours(ax, grid)
    labels: dict[tuple, list[str]] = {}
    series = {"A": ("o", "A-series (Table 2.2)"), "D": ("s", "D-series (Table 2.3)")}
    seen = set()
    for s in ships:
        w = loop_width(s.K, s.alpha) / DEG
        if s.name in highlight:
            ax.plot(s.L_over_V, w, "*", color="tab:red", ms=14, mec="k", mew=0.5, zorder=4,
                    label="asked for (--ship)" if "asked" not in seen else None)
            seen.add("asked")
            ax.annotate(s.name, (s.L_over_V, w), xytext=(10, -16), textcoords="offset points",
                        fontsize=8, color="tab:red", fontweight="bold",
                        arrowprops=dict(arrowstyle="-", color="tab:red", lw=0.6))
            continue
        mark, name = series.get(s.name[0], ("^", "other ships"))
        ax.plot(s.L_over_V, w, mark, color="tab:blue", ms=6, zorder=3,
                label=name if name not in seen else None)
        seen.add(name)
        labels.setdefault((round(s.L_over_V, 1), round(w, 1)), []).append(s.name)
    for (x, y), names in labels.items():
        ax.annotate(", ".join(names), (x, y), xytext=(5, 3), textcoords="offset points",
                    fontsize=7)
    ax.set_title(f"Difficulty for a helmsman (Fig. 2.19): T2' = {grid.T2_nd}, T3' = {grid.T3_nd}, "
                 f"TE = {grid.TE} s\nshading: required lead < 20, 20-30, 30-40, > 40 deg",
                 fontsize=9)
    if seen:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(True, which="both", alpha=0.3)
    return save_figure(fig, path)
