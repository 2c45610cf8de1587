"""Figures of a trial and of a study (matplotlib, Agg). Compute lives elsewhere;
each function takes results and a path and writes one PNG."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.ticker import MaxNLocator

from shiphandling.sim.frequency import plant_phase, plant_response

from ..report.notes import mark_notes
from ..report.plotting import page_figure, pyplot, save_figure
from ..report.rounding import interval_text
from .operator_fit import MODELS
from .trial import TrialAnalysis

__all__ = ["plot_time_histories", "plot_spectra", "plot_describing_function",
           "plot_open_loop", "plot_study_scores", "plot_learning_curves", "trial_figures"]


_plt = pyplot
_save = save_figure


def _title(a: TrialAnalysis) -> str:
    return f"{a.spec.participant} {a.spec.trial}: {a.ship.name} in '{a.spec.sea.name}'"


def plot_time_histories(a: TrialAnalysis, path: Path | None = None):
    f = a.frame
    run_in = a.spec.run_in_s
    fig, ax = page_figure("course time histories", path, 3, 1, figsize=(9, 6.5), sharex=True,
                          margins=dict(left=0.11, right=0.983, bottom=0.09, top=0.947,
                                       hspace=0.16))
    ax[0].plot(f.t_s, f.heading_error_deg, color="tab:blue", lw=0.8)
    ax[0].set_ylabel("heading error (deg)\n(course - heading)")
    ax[1].plot(f.t_s, f.helm_cmd_deg, color="tab:orange", lw=0.8, label="helm command delta*")
    ax[1].plot(f.t_s, f.rudder_deg, color="tab:green", lw=0.8, label="rudder delta")
    ax[1].set_ylabel("rudder (deg)")
    ax[1].legend(loc="upper right", fontsize=8)
    ax[2].plot(f.t_s, f.disturbance_degps, color="tab:gray", lw=0.6)
    ax[2].set_ylabel("disturbance i(t)\n(deg/s)")
    ax[2].set_xlabel("time (s)")
    for x in ax:
        x.axvspan(0, run_in, color="0.9", zorder=0)
        x.grid(alpha=0.3)
    mark_notes(ax, a.experimenter_notes)
    extra = ", red: experimenter notes" if a.experimenter_notes else ""
    ax[0].set_title(_title(a) + f"  (grey: {run_in:g} s run-in, not analysed{extra})", fontsize=10,
                    pad=14 if a.experimenter_notes else 6)
    return _save(fig, path)


def plot_spectra(a: TrialAnalysis, path: Path | None = None):
    fig, ax = page_figure("course spectra", path, figsize=(8, 4.8),
                          margins=dict(left=0.122, right=0.97, bottom=0.127, top=0.928))
    cs = a.spectra
    if cs is not None:
        m = (cs.omega > 0) & (cs.omega <= 3)
        top = 0.0
        for key, label, color in (("i", "disturbance i, (rad/s)^2 s", "tab:gray"),
                                  ("e", "heading error e, rad^2 s", "tab:blue"),
                                  ("d", "helm command delta*, rad^2 s", "tab:orange")):
            S = cs(key, key)[m]
            top = max(top, float(np.nanmax(S)) if S.size else 0.0)
            ax.loglog(cs.omega[m], S, label=label, color=color, lw=1)
        ax.set_xlim(cs.omega[m][0], 3)
        if top > 0:                               # six decades: the rest is leakage noise
            ax.set_ylim(top * 1e-6, top * 3)
    else:
        ax.text(0.5, 0.5, "spectra not estimated (see notes)", ha="center", transform=ax.transAxes)
    ax.set_xlabel("omega (rad/s)")
    ax.set_ylabel("one-sided spectral density\n(unit of the signal squared x s)")
    ax.set_title(_title(a) + ": Welch spectra of the analysed part", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    if cs is not None:
        ax.legend(fontsize=8, loc="lower left")
    return _save(fig, path)


def plot_describing_function(a: TrialAnalysis, path: Path | None = None, truth=None):
    """Bode plot of G_H with its confidence band, the fit, and the coherence."""
    fig, ax = page_figure("course describing function", path, 3, 1, figsize=(8, 7.5),
                          sharex=True, gridspec_kw={"height_ratios": [3, 3, 1.6]},
                          margins=dict(left=0.13, right=0.981, bottom=0.081, top=0.954,
                                       hspace=0.1))
    df = a.df
    if df is None:
        ax[0].text(0.5, 0.5, "describing function not estimated (see notes)", ha="center",
                   transform=ax[0].transAxes)
        return _save(fig, path)
    m = df.in_band()
    w = df.omega[m]
    lo, hi = df.gain_band_db()
    ph = np.degrees(df.phase[m])
    half = np.degrees(df.phase_band()[m])
    style = dict(marker="o", ms=3, lw=1) if df.method != "fourier" else dict(marker="o", ms=4, lw=0)
    ax[0].fill_between(w, np.maximum(lo[m], df.gain_db[m] - 30), hi[m], color="tab:blue", alpha=0.2,
                       label=f"{100 * df.confidence:.0f}% band")
    ax[0].semilogx(w, df.gain_db[m], color="tab:blue", label=f"G_H ({df.method})", **style)
    ax[1].fill_between(w, ph - half, ph + half, color="tab:blue", alpha=0.2)
    ax[1].semilogx(w, ph, color="tab:blue", **style)
    loose = ~df.resolved[m]
    if loose.any():
        for axis, y in ((ax[0], df.gain_db[m]), (ax[1], ph)):
            axis.plot(w[loose], y[loose], "o", ms=6, mfc="white", mec="tab:blue",
                      label="not resolved to +-1 dB" if axis is ax[0] else None)
    loop = a.loop
    if loop is not None and loop.crossover_ci_rad_s:
        for axis in ax[:2]:
            axis.axvspan(*loop.crossover_ci_rad_s, color="tab:orange", alpha=0.15,
                         label="crossover interval" if axis is ax[0] else None)
            axis.axvline(loop.crossover_rad_s, color="tab:orange", lw=1)
    wf = np.logspace(np.log10(w[0]), np.log10(w[-1]), 200)
    if a.fit is not None:
        G = a.fit.response(wf)
        p = a.fit.params
        lag = "" if "TI" in MODELS.get(a.fit.model, {}) else f" TI={p['TI']:.2f}"
        lab = (f"McRuer fit ({a.fit.model}) Kp={p['Kp']:.2f} TL={p['TL']:.1f}{lag} "
               + (f"tau+TN={a.fit.tau_effective:.2f} s" if np.isfinite(a.fit.tau_effective) else
                  f"tau+TI+TN={a.fit.total_lag:.2f} s"))
        ax[0].semilogx(wf, 20 * np.log10(np.abs(G)), color="tab:red", lw=1, label=lab)
        ax[1].semilogx(wf, np.degrees(np.unwrap(np.angle(G))), color="tab:red", lw=1)
    if truth is not None:
        G = truth(wf)
        ax[0].semilogx(wf, 20 * np.log10(np.abs(G)), "k--", lw=1, label="true")
        ax[1].semilogx(wf, np.degrees(np.unwrap(np.angle(G))), "k--", lw=1)
    ax[2].semilogx(w, df.coherence[m], color="tab:purple", marker=".", lw=1)
    ax[2].set_ylim(0, 1.05)
    ax[0].set_ylabel("gain (dB, rad/rad)")
    ax[1].set_ylabel("phase (deg)\n(+ = lead)")
    ax[2].set_ylabel("coherence\ni - delta* (0-1)")
    ax[2].set_xlabel("omega (rad/s)")
    ax[0].legend(fontsize=8, loc="best")
    ax[0].set_title(_title(a) + ": helmsman describing function (2.6)", fontsize=10)
    for x in ax:
        x.grid(True, which="both", alpha=0.3)
    return _save(fig, path)


def _with_ci(value: float, ci) -> str:
    """'30.0 [29.9, 30.1]', rounded to the interval (analysis.report.rounding); the value
    alone without an interval."""
    return interval_text(value, *(ci or (None, None)))


def plot_open_loop(a: TrialAnalysis, path: Path | None = None):
    """|L| and phase of L = G_H G_G G_S with crossover and phase margin; plant phase."""
    fig, ax = page_figure("course open loop", path, 2, 1, figsize=(8, 6.5), sharex=True,
                          margins=dict(left=0.105, right=0.981, bottom=0.094, top=0.947,
                                       hspace=0.075))
    df = a.df
    if df is None:
        ax[0].text(0.5, 0.5, "no describing function, no open loop", ha="center",
                   transform=ax[0].transAxes)
        return _save(fig, path)
    m = df.in_band()
    w = df.omega[m]
    L = df.G[m] * plant_response(a.ship, w)
    Lph = np.degrees(df.phase[m] + plant_phase(a.ship, w))
    wf = np.logspace(np.log10(w[0]), np.log10(w[-1]), 300)
    ax[0].semilogx(w, 20 * np.log10(np.abs(L)), "o-", ms=3, color="tab:blue", label="|L| measured G_H x model")
    ax[0].axhline(0, color="k", lw=0.8)
    ax[1].semilogx(w, Lph, "o-", ms=3, color="tab:blue", label="phase of L")
    ax[1].semilogx(wf, np.degrees(plant_phase(a.ship, wf)), color="tab:gray", lw=1,
                   label="ship + gear G_G G_S")
    ax[1].axhline(-180, color="k", lw=0.8)
    lp = a.loop
    if lp and np.isfinite(lp.crossover_rad_s):
        for x in ax:
            x.axvline(lp.crossover_rad_s, color="tab:red", lw=1, ls="--")
        ax[1].annotate(f"crossover {_with_ci(lp.crossover_rad_s, lp.crossover_ci_rad_s)} "
                       f"rad/s\nphase margin {_with_ci(lp.phase_margin_deg, lp.phase_margin_ci_deg)}"
                       f" deg\nhelmsman lead {_with_ci(lp.helmsman_lead_deg, lp.helmsman_lead_ci_deg)}"
                       f" deg\n({'local estimate' if lp.estimator == 'local' else 'from the bins'}"
                       ", 95 % intervals)",
                       xy=(lp.crossover_rad_s, -180 + lp.phase_margin_deg), xytext=(0.6, 0.66),
                       textcoords="axes fraction", fontsize=8,
                       bbox=dict(facecolor="white", edgecolor="0.7", alpha=0.9),
                       arrowprops=dict(arrowstyle="->", color="tab:red"))
    elif getattr(a, "withheld", None):
        ax[0].text(0.98, 0.95, "crossover, margin and lead withheld:\n"
                   + a.withheld["crossover_rad_s"].replace("; ", "\n"), ha="right", va="top",
                   transform=ax[0].transAxes, fontsize=8, color="tab:red",
                   bbox=dict(facecolor="white", edgecolor="tab:red", alpha=0.9))
    ax[1].axvline(a.omega_theta_c, color="tab:green", lw=1, ls=":",
                  label=f"least required lead ({-a.theta_c_deg:.1f} deg) at {a.omega_theta_c:.3f} rad/s")
    ax[0].set_ylabel("|L| (dB)")
    ax[1].set_ylabel("phase (deg)")
    ax[1].set_xlabel("omega (rad/s)")
    ax[1].legend(fontsize=8, loc="lower left")
    ax[0].set_title(_title(a) + ": open loop helmsman x gear x ship", fontsize=10)
    for x in ax:
        x.grid(True, which="both", alpha=0.3)
    return _save(fig, path)


def plot_study_scores(rows: list[dict], path: Path | None = None):
    """rms heading and rms rudder against theta_c, per L/V (as Fig. 2.16)."""
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(10, 4.2), dpi=100)
    groups = sorted({round(r["L_over_V"]) for r in rows})
    for g in groups:
        sel = [r for r in rows if round(r["L_over_V"]) == g]
        x = [-r["theta_c_deg"] for r in sel]
        ax[0].plot(x, [r["rms_heading_deg"] for r in sel], "o", label=f"L/V = {g} s")
        ax[1].plot(x, [r["rms_rudder_deg"] for r in sel], "o", label=f"L/V = {g} s")
    for x, lab in zip(ax, ("rms heading error (deg)", "rms rudder (deg)")):
        x.set_xlabel("required phase lead -theta_c (deg)")
        x.set_ylabel(lab)
        x.set_ylim(bottom=0)
        x.grid(alpha=0.3)
        x.legend(fontsize=8)
    ax[0].set_title("scores against the ship's phase compensation angle (Fig. 2.16)", fontsize=10)
    return _save(fig, path)


def plot_ratings(rows: list[dict], path: Path | None = None):
    """The volunteers' ratings - raw NASA-TLX (0-100) and the handling-qualities rating
    (1-10) - against the required lead -theta_c and against the rms heading error."""
    plt = _plt()
    fig, ax = plt.subplots(2, 2, figsize=(10, 7), dpi=100)
    for j, (key, label, top) in enumerate((("tlx_raw", "NASA-TLX, raw (0-100)", 100),
                                           ("handling_rating", "handling rating (1-10)", 10))):
        sel = [r for r in rows if r.get(key) is not None]
        for i, (xkey, xlabel) in enumerate((("theta_c_deg", "required phase lead -theta_c (deg)"),
                                            ("rms_heading_deg", "rms heading error (deg)"))):
            x = [(-r[xkey] if xkey == "theta_c_deg" else r[xkey]) for r in sel]
            ax[j, i].plot(x, [r[key] for r in sel], "o", color="tab:purple")
            ax[j, i].set_xlabel(xlabel)
            ax[j, i].set_ylabel(label)
            ax[j, i].set_ylim(0 if top == 100 else 0.5, top + (0 if top == 100 else 0.5))
            if xkey == "rms_heading_deg":
                ax[j, i].set_xlim(left=0, right=max([1.0] + [v * 1.15 for v in x]))
            if top == 10:
                ax[j, i].set_yticks(range(1, 11))
            ax[j, i].grid(alpha=0.3)
    ax[0, 0].set_title("workload and handling ratings after each trial", fontsize=10)
    return _save(fig, path)


def plot_learning_curves(curves, path: Path | None = None, score: str = "rms_heading_deg"):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4), dpi=100)
    for p in curves.columns:
        ax.plot(curves.index, curves[p], "o-", label=str(p))
    ax.set_xlabel("trial in session")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylabel(score.replace("_", " ").replace(" deg", " (deg)"))
    ax.grid(alpha=0.3)
    if len(curves.columns) <= 12:
        ax.legend(fontsize=8)
    ax.set_title("learning curves", fontsize=10)
    return _save(fig, path)


def trial_figures(a: TrialAnalysis, folder: Path) -> dict[str, Path]:
    folder = Path(folder)
    return {
        "time histories": plot_time_histories(a, folder / "time.png"),
        "spectra": plot_spectra(a, folder / "spectra.png"),
        "describing function": plot_describing_function(a, folder / "describing_function.png"),
        "open loop": plot_open_loop(a, folder / "open_loop.png"),
    }
