"""Headless throughput of the simulation core against python-control.

10-minute trials (dt = 0.05 s, 12,000 steps), nonlinear E10-10 with its
rate-limited gear, a PD helmsman in the loop and a random yaw-rate disturbance,
for 1, 100 and 10,000 simultaneous trials. Baseline: python-control's
``input_output_response`` on the same closed-loop nonlinear system (one trial).
Target: batches >= 100x python-control's trial-steps/s; one trial >= 1x.
"""
import time

import control
import numpy as np

from shipdata.ships import load_ship
from sim.core import BatchSimulation, Simulation

DT, N_STEPS = 0.05, 12_000
KP, TD = 2.0, 20.0


def python_control_baseline(ship, dist):
    K, T1, T2, T3, alpha = ship.K, ship.T1, ship.T2, ship.T3, ship.alpha
    TE, rate, lim = ship.TE_eff, ship.rate_max_eff, ship.rudder_max

    def f(t, x, u, params):
        psi, r, z, delta = x
        d = u[0]
        cmd = np.clip(-KP * (psi + TD * (r + d)), -lim, lim)
        ddelta = np.clip((cmd - delta) / TE, -rate, rate)
        rdot = (z + K * T3 * delta) / (T1 * T2)
        zdot = -(T1 + T2) * rdot - r - alpha * r**3 + K * delta
        return [r + d, rdot, zdot, ddelta]

    sys = control.nlsys(f, None, inputs=1, states=4, outputs=4, name="ship")
    t = np.arange(N_STEPS + 1) * DT
    t0 = time.perf_counter()
    control.input_output_response(sys, t, np.append(dist, dist[-1]), X0=[0, 0, 0, 0])
    return time.perf_counter() - t0


def ours_single(ship, dist):
    sim = Simulation(ship, DT)
    s = sim.state
    t0 = time.perf_counter()
    for k in range(N_STEPS):
        s = sim.step(-KP * (s.psi + TD * (s.r + s.disturbance)), dist[k])
    return time.perf_counter() - t0


def ours_batch(ship, dist):
    n = dist.shape[0]
    sim = BatchSimulation(ship, n, DT)
    s = sim.state
    t0 = time.perf_counter()
    for k in range(N_STEPS):
        s = sim.step(-KP * (s.psi + TD * (s.r + s.disturbance)), dist[:, k])
    return time.perf_counter() - t0


def main():
    ship = load_ship("E10-10")
    rng = np.random.default_rng(0)
    base_s = python_control_baseline(ship, rng.normal(0, 0.002, N_STEPS))
    base = N_STEPS / base_s
    print(f"baseline python-control input_output_response, 1 trial: {base_s:.2f} s, "
          f"{base:,.0f} trial-steps/s")
    for n in (1, 100, 10_000):
        dist = rng.normal(0, 0.002, (n, N_STEPS)) if n > 1 else rng.normal(0, 0.002, N_STEPS)
        secs = ours_single(ship, dist) if n == 1 else ours_batch(ship, dist)
        rate = n * N_STEPS / secs
        api = "Simulation.step" if n == 1 else "BatchSimulation.step"
        print(f"{api:22s} {n:6d} trials: {secs:7.2f} s, {rate:14,.0f} trial-steps/s, "
              f"ratio {rate / base:9.1f}x")


if __name__ == "__main__":
    main()
