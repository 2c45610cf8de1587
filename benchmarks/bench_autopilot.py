"""The (Kp, TD) power-loss map at 100 x 100 points with 2,000 frequencies (E10-10,
standard sea): the vectorised frequency-response method against a loop that builds
python-control transfer functions (4.3), (4.4), (4.6) and evaluates them point by
point (timed on 200 points and scaled to the map, stated). Target: >= 20x, map < 2 s.
"""
import time

import control
import numpy as np

from shiphandling.analysis.autopilot.power_loss import frequency_grid, power_loss, weights_for_ship
from shiphandling.shipdata.seas import load_sea
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.disturbance import yaw_disturbance_spectrum


def control_point(Kp, TD, ship, grid, w):
    s = control.tf("s")
    den = (1 + ship.TE_eff * s) * (1 + ship.T1 * s) * (1 + ship.T2 * s)
    Q = s * den + Kp * ship.K * (1 + TD * s) * (1 + ship.T3 * s)
    H_psi, H_r = den / Q, s * den / Q
    H_d = -Kp * (1 + TD * s) * (1 + ship.T1 * s) * (1 + ship.T2 * s) / Q
    mag = [np.asarray(control.frequency_response(H, grid.omega).magnitude).ravel()
           for H in (H_psi, H_r, H_d)]
    psi2 = np.sum(mag[0] ** 2 * grid.total)
    r2 = np.sum(mag[1] ** 2 * grid.low) * ship.L_over_V**2
    d2 = np.sum(mag[2] ** 2 * grid.total)
    return w.l1 * psi2 + w.l2 * d2 + w.l3 * r2


def main():
    ship = load_ship("E10-10")
    grid = frequency_grid(yaw_disturbance_spectrum(ship, load_sea("standard")), n=2000)
    w = weights_for_ship(ship)
    Kp, TD = np.meshgrid(np.linspace(0.05, 4, 100), np.linspace(0, 80, 100), indexing="ij")
    t0 = time.perf_counter()
    pl = power_loss(Kp, TD, ship, grid, w)
    t_vec = time.perf_counter() - t0
    idx = np.random.default_rng(0).choice(Kp.size, 200, replace=False)
    t0 = time.perf_counter()
    ref = [control_point(Kp.flat[i], TD.flat[i], ship, grid, w) for i in idx]
    t_loop = (time.perf_counter() - t0) / len(idx) * Kp.size
    ok = np.isfinite(pl.J.flat[idx])
    err = np.max(np.abs(np.asarray(ref)[ok] / pl.J.flat[idx][ok] - 1))
    print(f"map 100 x 100, 2000 frequencies: vectorised {t_vec:.2f} s (target < 2 s); "
          f"python-control loop {t_loop:.0f} s for the map (from 200 points); "
          f"ratio {t_loop / t_vec:.0f}x (target >= 20x); max relative difference {err:.1e}")


if __name__ == "__main__":
    main()
