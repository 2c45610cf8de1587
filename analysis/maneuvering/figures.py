"""Maneuver figures in the forms naval architects use: heading and rudder against time
with the execute headings and overshoots (zig-zag); the track in ship lengths with
advance, transfer and tactical diameter marked against the IMO limits (turning
circle); steady yaw rate against rudder with the analytic S-curve of (AII.1),
K delta = r + alpha r^3, and its +-delta_c (spirals); yaw rate against time with the
residual rate of (AII.1) (pull-out)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..report.plotting import pyplot, save_figure

__all__ = ["plot_maneuver"]

_LIMIT = dict(color="tab:red", lw=1.0, ls="--")
_GUIDE = dict(color="k", lw=0.6, ls=":")


def _deg(x) -> str:
    return "not reached" if x != x else f"{x:.1f} deg"


def _zigzag(ax, m, ship):
    ax.plot(m.t, np.degrees(m.psi), label="heading")
    ax.plot(m.t, np.degrees(m.delta), label="rudder")
    for y in (m.execute_deg, -m.execute_deg):
        ax.axhline(y, **_GUIDE)
    ax.text(m.t[-1], m.execute_deg, " execute", va="bottom", ha="right", fontsize=8)
    for which, over, side in (("1st", m.first_overshoot_deg, 1), ("2nd",
                                                                  m.second_overshoot_deg, -1)):
        if over == over:
            y = side * (m.execute_deg + over)
            ax.annotate(f"{which} overshoot {over:.1f} deg", (0, y), xytext=(4, 3 * side),
                        textcoords="offset points", fontsize=8,
                        va="bottom" if side > 0 else "top")
            ax.axhline(y, color="tab:blue", lw=0.5, alpha=0.5)
    ax.set_xlabel("time from the first rudder order (s)")
    ax.set_ylabel("heading, rudder (deg; + = starboard)")
    ax.set_title(f"{m.ship}: {m.rudder_deg:g}/{m.execute_deg:g} zig-zag - overshoots "
                 f"{_deg(m.first_overshoot_deg)}, {_deg(m.second_overshoot_deg)}", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")


def _arrow(ax, a, b, text, color, **kw):
    ax.annotate("", b, a, arrowprops=dict(arrowstyle="<->", lw=0.9, color=color))
    ax.text((a[0] + b[0]) / 2, (a[1] + b[1]) / 2, text, color=color, fontsize=8, **kw)


def _turning(ax, m, ship):
    L = m.L
    turn = m.psi <= 2 * math.pi                    # one full circle is enough to read
    ax.plot(m.y[turn] / L, m.x[turn] / L, label="track (pivot point)")
    adv, tr, td = m.advance_m / L, m.transfer_m / L, m.tactical_diameter_m / L
    x180 = np.interp(math.pi, m.psi, m.x) / L
    ax.plot([tr], [adv], "o", color="tab:orange", label="heading changed 90 deg")
    ax.plot([td], [x180], "s", color="tab:green", label="heading changed 180 deg")
    _arrow(ax, (-0.35, 0), (-0.35, adv), f"advance\n{adv:.2f} L ", "tab:orange",
           ha="right", va="center")
    _arrow(ax, (0, adv + 0.25), (tr, adv + 0.25), f"transfer {tr:.2f} L", "tab:orange",
           ha="center", va="bottom")
    _arrow(ax, (0, x180), (td, x180), f"tactical diameter {td:.2f} L", "tab:green",
           ha="center", va="bottom")
    if m.rudder_deg == 35.0:
        ax.axhline(4.5, **_LIMIT, label="IMO limit: advance 4.5 L")
        ax.axvline(5.0, **{**_LIMIT, "ls": "-."}, label="IMO limit: tactical diameter 5 L")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("transfer (ship lengths, to starboard)")
    ax.set_ylabel("advance (ship lengths)")
    ax.set_title(f"{m.ship}: turning circle at {m.rudder_deg:g} deg rudder "
                 f"(L = {L:g} m; Nomoto model: no drift angle, no speed loss)", fontsize=10)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))


def _s_curve(ax, ship, rates_degps):
    """The analytic steady turn of (AII.1): delta = (r + alpha r^3) / K, and +-delta_c."""
    from shiphandling.sim.ship import loop_width

    top = float(np.max(np.abs(rates_degps))) if len(rates_degps) else 1.0
    r = np.radians(np.linspace(-top, top, 401))
    ax.plot(np.degrees((r + ship.alpha * r**3) / ship.K), np.degrees(r), color="0.5", lw=1.0,
            label="(AII.1): K delta = r + alpha r^3")
    half = math.degrees(loop_width(ship.K, ship.alpha)) / 2
    if half > 0:
        for x in (-half, half):
            ax.axvline(x, **{**_LIMIT, "color": "tab:purple"})
        ax.text(half, 0, f" +-delta_c = +-{half:.2f} deg", color="tab:purple", fontsize=8,
                va="bottom")


def _spiral(ax, m, ship):
    style = "o-" if m.kind == "direct" else "o"
    ax.plot(m.rudder_deg, m.rate_degps, style, ms=3, lw=0.8, label="simulated")
    if ship is not None:
        _s_curve(ax, ship, m.rate_degps)
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel("rudder (deg, + = starboard)")
    ax.set_ylabel("steady yaw rate (deg/s)")
    name = "direct (Dieudonne)" if m.kind == "direct" else "reverse (Bech)"
    width = "not read (sweep inside the loop)" if m.loop_width_deg != m.loop_width_deg \
        else f"{m.loop_width_deg:.2f} deg"
    ax.set_title(f"{m.ship}: {name} spiral - loop width {width}", fontsize=10)
    ax.legend(fontsize=8, loc="upper left")


def _pull_out(ax, m, ship):
    ax.plot(m.t, m.r, label="yaw rate")
    ax.axhline(0, color="k", lw=0.5)
    if ship is not None and ship.alpha < 0:
        r_res = math.degrees(math.sqrt(-1.0 / ship.alpha))
        ax.axhline(math.copysign(r_res, m.initial_rate_degps), **_GUIDE,
                   label=f"(AII.1) zero-rudder turn {r_res:.3f} deg/s")
    ax.set_xlabel("time after the rudder is returned to midships (s)")
    ax.set_ylabel("yaw rate (deg/s)")
    ax.set_title(f"{m.ship}: pull-out from {m.rudder_deg:g} deg - residual "
                 f"{m.residual_rate_degps:.3f} deg/s", fontsize=10)
    ax.legend(fontsize=8)


_DRAW = {"ZigZag": _zigzag, "TurningCircle": _turning, "Spiral": _spiral, "PullOut": _pull_out}


def plot_maneuver(result, path: Path | None = None, ship=None):
    """A figure of one maneuver result of sim.maneuvers; ``ship`` (its ShipParams) adds
    the analytic curves of (AII.1)."""
    plt = pyplot()
    wide = type(result).__name__ == "TurningCircle"         # room for the legend beside
    fig, ax = plt.subplots(figsize=(10 if wide else 8, 5.5), dpi=100)
    _DRAW[type(result).__name__](ax, result, ship)
    ax.grid(alpha=0.3)
    return save_figure(fig, path)
