"""Figures of a DP trial and of an allocator comparison (matplotlib, Agg). Each
function takes results and a path and writes one PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from shiphandling.sim.dp.vessel import VesselParams

from ..report.notes import mark_notes
from ..report.plotting import page_figure, pyplot, save_figure
from .trial import DPTrialAnalysis

__all__ = ["plot_dp_track", "plot_dp_offsets", "plot_dp_forces", "plot_dp_thrusters",
           "plot_allocator_comparison", "dp_trial_figures"]


def _title(a: DPTrialAnalysis) -> str:
    return f"{a.spec.participant} {a.spec.trial}: {a.spec.allocator_label}, weather '{a.spec.weather.name}'"


def _run_in(a: DPTrialAnalysis) -> float:
    return a.spec.run_in_s


def _shade_run_in(axes, run_in: float) -> None:
    for x in np.atleast_1d(axes):
        x.axvspan(0, run_in, color="0.9", zorder=0)
        x.grid(alpha=0.3)


def _hull(ax, vessel: VesselParams, north, east, psi, **style) -> None:
    pts = vessel.hull_outline()
    c, s = np.cos(psi), np.sin(psi)
    n = north + c * pts[:, 0] - s * pts[:, 1]
    e = east + s * pts[:, 0] + c * pts[:, 1]
    ax.fill(np.append(e, e[0]), np.append(n, n[0]), **style)


def plot_dp_track(a: DPTrialAnalysis, path: Path | None = None):
    """Plan view, north up: the track of midships, the target, the hull at start and end."""
    f, spec = a.frame, a.spec
    vessel = spec.vessel
    target = spec.target
    fig, ax = page_figure("dp track", path, 1, 2, figsize=(11, 5),
                          margins=dict(left=0.014, right=0.986, bottom=0.117, top=0.871,
                                       wspace=0.021))
    late = f.t_s >= _run_in(a)
    _hull(ax[0], vessel, f.north_m.iloc[0], f.east_m.iloc[0], f.heading_rad.iloc[0],
          color="0.85", ec="0.5", label="start")
    _hull(ax[0], vessel, f.north_m.iloc[-1], f.east_m.iloc[-1], f.heading_rad.iloc[-1],
          color="tab:blue", alpha=0.35, ec="tab:blue", label="end")
    ax[0].plot(f.east_m, f.north_m, color="0.3", lw=0.8)
    ax[0].plot(target[1], target[0], "r+", ms=14, mew=2, label="target")
    ax[0].set_aspect("equal")
    ax[0].set_title("vessel (to scale)", fontsize=10)
    ax[1].plot(f.east_offset_m[~late], f.north_offset_m[~late], color="0.7", lw=0.8, label="run-in")
    ax[1].plot(f.east_offset_m[late], f.north_offset_m[late], color="tab:blue", lw=0.8,
               label="analysed")
    ax[1].plot(0, 0, "r+", ms=14, mew=2)
    lim = max(1.0, float(np.max(np.abs(f[["east_offset_m", "north_offset_m"]].to_numpy()))) * 1.1)
    ax[1].set_xlim(-lim, lim)
    ax[1].set_ylim(-lim, lim)
    ax[1].set_aspect("equal")
    ax[1].set_title("offset of midships from the target", fontsize=10)
    for x in ax:
        x.set_xlabel("east (m)")
        x.set_ylabel("north (m)")
        x.grid(alpha=0.3)
    ax[0].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    ax[1].legend(fontsize=8, loc="upper right")
    fig.suptitle(_title(a), fontsize=11)
    return save_figure(fig, path)


def plot_dp_offsets(a: DPTrialAnalysis, path: Path | None = None):
    f = a.frame
    fig, ax = page_figure("dp offsets", path, 2, 1, figsize=(9, 5.5), sharex=True,
                          margins=dict(left=0.075, right=0.983, bottom=0.106, top=0.938,
                                       hspace=0.095))
    ax[0].plot(f.t_s, f.north_offset_m, lw=0.8, label="north")
    ax[0].plot(f.t_s, f.east_offset_m, lw=0.8, label="east")
    ax[0].plot(f.t_s, f.position_offset_m, lw=1.0, color="k", label="distance")
    ax[0].set_ylabel("position offset (m)")
    ax[0].legend(fontsize=8, loc="upper right")
    ax[1].plot(f.t_s, f.heading_offset_deg, lw=0.8, color="tab:red")
    ax[1].set_ylabel("heading offset (deg)")
    ax[1].set_xlabel("time (s)")
    _shade_run_in(ax, _run_in(a))
    mark_notes(ax, a.experimenter_notes)
    ax[0].set_title(_title(a) + f"  (grey: {_run_in(a):g} s run-in, not analysed)", fontsize=10,
                    pad=14 if a.experimenter_notes else 6)
    return save_figure(fig, path)


def plot_dp_forces(a: DPTrialAnalysis, path: Path | None = None):
    """tau commanded and delivered by the rate-limited thrusters."""
    f = a.frame
    fig, ax = page_figure("dp forces", path, 3, 1, figsize=(9, 6.5), sharex=True,
                          margins=dict(left=0.087, right=0.983, bottom=0.09, top=0.947,
                                       hspace=0.13))
    for x, (c, d, lab, scale) in zip(ax, (("X_cmd_N", "X_act_N", "X (kN)", 1e-3),
                                          ("Y_cmd_N", "Y_act_N", "Y (kN)", 1e-3),
                                          ("N_cmd_Nm", "N_act_Nm", "N (MN m)", 1e-6))):
        x.plot(f.t_s, f[c] * scale, lw=0.8, color="0.4", label="commanded")
        x.plot(f.t_s, f[d] * scale, lw=0.8, color="tab:green", label="delivered")
        x.set_ylabel(lab)
    ax[0].legend(fontsize=8, loc="upper right")
    ax[-1].set_xlabel("time (s)")
    _shade_run_in(ax, _run_in(a))
    ax[0].set_title(_title(a) + ": force command and thrusters' delivery", fontsize=10)
    return save_figure(fig, path)


def plot_dp_thrusters(a: DPTrialAnalysis, path: Path | None = None):
    """Each thruster's azimuth (commanded, actual; red where slew-limited) and thrust."""
    f = a.frame
    names = list(a.thrusters["thruster"])
    fig, ax = page_figure("dp thrusters", path, 2, len(names), figsize=(4 * len(names), 5.5),
                          sharex=True, squeeze=False,
                          margins=dict(left=0.07, right=0.988, bottom=0.106, top=0.883,
                                       wspace=0.197, hspace=0.104))
    for i, name in enumerate(names, start=1):
        top, bot = ax[0, i - 1], ax[1, i - 1]
        top.plot(f.t_s, f[f"thr{i}_azimuth_cmd_deg"], ".", ms=1, color="0.6", label="commanded")
        act = f[f"thr{i}_azimuth_deg"]
        top.plot(f.t_s, act, ".", ms=1.2, color="tab:blue", label="actual")
        lim = f[f"thr{i}_slew_limited"] > 0.5
        top.plot(f.t_s[lim], act[lim], ".", ms=2, color="tab:red", label="at slew limit")
        top.set_ylim(-185, 185)
        top.set_yticks(range(-180, 181, 90))
        top.set_title(name, fontsize=10)
        bot.plot(f.t_s, f[f"thr{i}_thrust_cmd_N"] / 1e3, lw=0.8, color="0.6", label="commanded")
        bot.plot(f.t_s, f[f"thr{i}_thrust_N"] / 1e3, lw=0.8, color="tab:blue", label="actual")
        bot.set_xlabel("time (s)")
        _shade_run_in([top, bot], _run_in(a))
    ax[0, 0].set_ylabel("azimuth (deg)")
    ax[1, 0].set_ylabel("thrust (kN)")
    ax[0, 0].legend(fontsize=7, loc="lower left", markerscale=6)
    ax[1, 0].legend(fontsize=7, loc="upper right")
    fig.suptitle(_title(a), fontsize=11)
    return save_figure(fig, path)


NOISE_TOLERANCE = {"rms_force_error_N": 1e-3, "slew_limit_s": 1e-9}
"""Below these a comparison bar is floating-point noise and is drawn as zero (N, s)."""


def plot_allocator_comparison(table, path: Path | None = None):
    """Mean (bars) and standard deviation (whiskers) per allocator and weather."""
    plt = pyplot()
    metrics = (("rms_position_m", "rms position offset (m)"),
               ("rms_heading_deg", "rms heading offset (deg)"),
               ("thrust_cost", "J = integral ||T_ex|| dt (allocator units x s)"),
               ("slew_limit_s", "time at slew limit (s)"),
               ("azimuth_reversals", "azimuth reversals"),
               ("rms_force_error_N", "rms force error (N)"))
    allocators = sorted(table.allocator.unique())
    weathers = list(dict.fromkeys(table.weather))
    width = 0.8 / len(allocators)
    colors = pyplot().get_cmap("tab10")
    fig, ax = plt.subplots(2, 3, figsize=(12, 6.5), dpi=100)
    for x, (m, lab) in zip(ax.flat, metrics):
        scale = np.nanmax(np.abs(table[f"{m}_mean"].to_numpy(float))) if len(table) else 0.0
        tol = NOISE_TOLERANCE.get(m, 0.0)
        for j, alloc in enumerate(allocators):
            rows = table[table.allocator == alloc].set_index("weather").reindex(weathers)
            pos = np.arange(len(weathers)) + (j - (len(allocators) - 1) / 2) * width
            mean, sd = rows[f"{m}_mean"].to_numpy(float), rows[f"{m}_sd"].fillna(0.0).to_numpy(float)
            zero = np.abs(mean) <= tol            # rounding noise, not a force error
            x.bar(pos, np.where(zero, 0.0, mean), width * 0.92, yerr=np.where(zero, 0.0, sd),
                  capsize=2, color=colors(j), label=alloc)
        x.axhline(0.0, color="k", lw=0.8)
        if not scale > tol:
            x.set_ylim(-1, 1)
            x.text(0.5, 0.6, "zero for every allocator", transform=x.transAxes, ha="center",
                   fontsize=8, color="0.4")
        x.set_xticks(range(len(weathers)))
        x.set_xticklabels(weathers, fontsize=9)
        x.set_title(lab, fontsize=9)
        x.grid(axis="y", alpha=0.3)
    fig.suptitle("allocators compared (mean and standard deviation over trials)", fontsize=11)
    fig.legend(*ax[0, 0].get_legend_handles_labels(), loc="upper center", ncol=len(allocators),
               fontsize=9, bbox_to_anchor=(0.5, 0.95), frameon=False)
    return save_figure(fig, path, rect=(0, 0, 1, 0.91))


def dp_trial_figures(a: DPTrialAnalysis, folder: Path) -> dict[str, Path]:
    folder = Path(folder)
    return {"plan view": plot_dp_track(a, folder / "track.png"),
            "position and heading offsets": plot_dp_offsets(a, folder / "offsets.png"),
            "forces": plot_dp_forces(a, folder / "forces.png"),
            "thrusters": plot_dp_thrusters(a, folder / "thrusters.png")}
