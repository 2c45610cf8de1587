"""Figures of the autopilot analysis: J against TD for several Kp (Figs. 4.23-4.33) and
the (Kp, TD) map with J, phase-margin and crossover contours (Figs. 4.39, 4.43-4.53)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..report.plotting import pyplot, save_figure
from .power_loss import PowerLoss
from .stability import MarginMap, td_boundary

__all__ = ["plot_power_loss_curves", "plot_power_loss_map"]


def plot_power_loss_curves(curves: dict[float, PowerLoss], path: Path | None, title: str,
                           no_wind: dict[float, PowerLoss] | None = None) -> Path:
    fig, ax = pyplot().subplots(figsize=(8, 5), dpi=110)
    for i, (Kp, pl) in enumerate(curves.items()):
        color = f"C{i}"
        ok = pl.stable
        ax.plot(pl.TD[ok], pl.J[ok], color=color, lw=1.5, label=f"Kp = {Kp:g}")
        if ok.any():
            first = np.flatnonzero(ok)[0]
            ax.plot(pl.TD[first], pl.J[first], "o", mfc="white", color=color, ms=7)
            k = np.argmin(np.where(ok, pl.J, np.inf))
            ax.plot(pl.TD[k], pl.J[k], "*", color=color, ms=11)
        if no_wind and Kp in no_wind:
            nw = no_wind[Kp]
            ax.plot(nw.TD[nw.stable], nw.J[nw.stable], color=color, lw=1, ls="--")
    ax.set_xlabel("TD (s)")
    ax.set_ylabel("J: propulsive energy loss (%)")
    finite = np.concatenate([pl.J[pl.stable] for pl in curves.values()])
    if finite.size:
        ax.set_ylim(0, min(np.nanmax(finite), 5 * np.nanmin(finite) + 1))
    ax.set_title(title + "\no = stability limit, * = minimum" +
                 (", dashed = wind switched off" if no_wind else ""), fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def plot_power_loss_map(pl: PowerLoss, mm: MarginMap, ship, path: Path | None, title: str,
                        extra_line=None) -> Path:
    fig, ax = pyplot().subplots(figsize=(8, 6), dpi=110)
    Kp, TD = pl.Kp, pl.TD
    J = np.where(np.isfinite(pl.J), pl.J, np.nan)
    cs = ax.contour(Kp, TD, J, levels=[0.5, 1, 2, 4, 8], colors="k", linewidths=1.3)
    ax.clabel(cs, fmt="J=%g%%", fontsize=8)
    pm = ax.contour(Kp, TD, mm.phase_margin_deg, levels=[0, 10, 20, 30, 40, 50],
                    colors="tab:blue", linewidths=0.9)
    ax.clabel(pm, fmt="PM %g°", fontsize=7)
    wc = ax.contour(Kp, TD, mm.crossover_rad_s, levels=[0.05, 0.1, 0.15, 0.2, 0.3],
                    colors="tab:green", linewidths=0.9, linestyles="--")
    ax.clabel(wc, fmt="wc %g", fontsize=7)
    k = Kp[:, 0] if Kp.ndim == 2 and np.all(Kp[:, 0] == Kp[:, -1]) else Kp[0]
    ax.plot(k, td_boundary(k, ship), color="tab:red", lw=2, label="Hurwitz boundary (AIV.19)")
    if extra_line is not None:
        ax.plot(*extra_line[0], color="tab:purple", lw=1.5, ls="-.", label=extra_line[1])
    ax.fill_between(k, 0, td_boundary(k, ship), color="tab:red", alpha=0.08)
    if np.isfinite(J).any():
        i = np.unravel_index(np.nanargmin(J), J.shape)
        ax.plot(Kp[i], TD[i], "*", color="gold", mec="k", ms=16, zorder=5,
                label=f"minimum J {J[i]:.3f} % (Kp {Kp[i]:.2f}, TD {TD[i]:.1f} s)")
    ax.set_xlabel("Kp (rad/rad)")
    ax.set_ylabel("TD (s)")
    ax.set_ylim(TD.min(), TD.max())
    ax.set_title(title + "\nblack J (%), blue phase margin, green dashed crossover (rad/s); "
                 "red: unstable", fontsize=9)
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3)
    return save_figure(fig, path)
