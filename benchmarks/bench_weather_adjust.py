"""Oscillation analysis over a 50 x 50 (Kp, TD) grid for one nonlinearity (dead band,
E10-10): the vectorised method against solving each point with a generic root finder
(scipy brentq on Im G = 0, then on N(x) = -1/G) in a loop; print the times and ratio."""
import time

import numpy as np
from scipy.optimize import brentq

from shiphandling.analysis.autopilot.weather_adjust_loss import df_deadband, oscillation_grid
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.frequency import plant_phase, plant_response
from shiphandling.sim.units import DEG


def point(Kp, TD, ship):
    def phase(w):
        return np.arctan(w * TD) + plant_phase(ship, w) + np.pi
    ws = np.geomspace(1e-3, 5, 200)
    p = phase(ws)
    mag = Kp * np.abs(1 + 1j * ws * TD) * np.abs(plant_response(ship, ws))
    idx = np.flatnonzero((p[:-1] < 0) & (p[1:] >= 0) & (mag[:-1] > 1))
    if idx.size == 0:
        return np.nan
    w0 = brentq(phase, ws[idx[0]], ws[idx[0] + 1], xtol=1e-12)
    g = Kp * abs(1 + 1j * w0 * TD) * abs(plant_response(ship, w0))
    f = lambda x: df_deadband(x) - 1 / g  # noqa: E731
    lo, hi = 1 + 1e-9, 1e4
    if f(lo) * f(hi) > 0:
        return np.nan
    return brentq(f, lo, hi, xtol=1e-10)


def main():
    ship = load_ship("E10-10")
    Kp, TD = np.meshgrid(np.linspace(0.1, 4, 50), np.linspace(0, 80, 50), indexing="ij")
    t0 = time.perf_counter()
    g = oscillation_grid("deadband", Kp, TD, ship, 1 * DEG)
    t_vec = time.perf_counter() - t0
    t0 = time.perf_counter()
    ref = np.array([point(k, t, ship) for k, t in zip(Kp.ravel(), TD.ravel())]).reshape(Kp.shape)
    t_loop = time.perf_counter() - t0
    both = np.isfinite(ref) & np.isfinite(g["x0"])
    err = np.max(np.abs(g["x0"][both] / ref[both] - 1))
    print(f"50 x 50 grid, dead band: vectorised {t_vec:.3f} s, root-finder loop {t_loop:.2f} s, "
          f"ratio {t_loop / t_vec:.0f}x; {both.sum()} oscillating points agree within {err:.1e} "
          f"(relative, x0)")


if __name__ == "__main__":
    main()
