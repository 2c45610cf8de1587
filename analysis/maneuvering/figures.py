"""Maneuver figures in the forms ship handlers know: heading and rudder against time
(zig-zag), the track (turning circle), yaw rate against rudder with the loop
(spirals), yaw rate against time (pull-out)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..report.plotting import pyplot, save_figure

__all__ = ["plot_maneuver"]


def _zigzag(ax, m):
    ax.plot(m.t, np.degrees(m.psi), label="heading")
    ax.plot(m.t, np.degrees(m.delta), label="rudder")
    for y in (m.execute_deg, -m.execute_deg):
        ax.axhline(y, color="k", lw=0.6, ls=":")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("heading, rudder (deg)")
    ax.set_title(f"{m.ship}: {m.rudder_deg:g}/{m.execute_deg:g} zig-zag - overshoots "
                 f"{m.first_overshoot_deg:.1f}, {m.second_overshoot_deg:.1f} deg", fontsize=10)
    ax.legend(fontsize=8)


def _turning(ax, m):
    ax.plot(m.y, m.x)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("transfer (m, to starboard)")
    ax.set_ylabel("advance (m)")
    ax.set_title(f"{m.ship}: turning circle at {m.rudder_deg:g} deg - advance "
                 f"{m.advance_m:.0f} m, tactical diameter {m.tactical_diameter_m:.0f} m",
                 fontsize=10)


def _spiral(ax, m):
    style = "o-" if m.kind == "direct" else "o"
    ax.plot(m.rudder_deg, m.rate_degps, style, ms=3, lw=0.8)
    ax.axhline(0, color="k", lw=0.5)
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel("rudder (deg, + = starboard)")
    ax.set_ylabel("steady yaw rate (deg/s)")
    name = "direct (Dieudonne)" if m.kind == "direct" else "reverse (Bech)"
    ax.set_title(f"{m.ship}: {name} spiral - loop width {m.loop_width_deg:.2f} deg",
                 fontsize=10)


def _pull_out(ax, m):
    ax.plot(m.t, m.r)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("time after the rudder is returned to midships (s)")
    ax.set_ylabel("yaw rate (deg/s)")
    ax.set_title(f"{m.ship}: pull-out from {m.rudder_deg:g} deg - residual "
                 f"{m.residual_rate_degps:.3f} deg/s", fontsize=10)


_DRAW = {"ZigZag": _zigzag, "TurningCircle": _turning, "Spiral": _spiral, "PullOut": _pull_out}


def plot_maneuver(result, path: Path | None = None):
    """A PNG of one maneuver result of sim.maneuvers."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 5), dpi=100)
    _DRAW[type(result).__name__](ax, result)
    ax.grid(alpha=0.3)
    return save_figure(fig, path)
