"""Headless throughput of the simulation core, each API against the baseline it must beat.

10-minute trials (dt = 0.05 s, 12,000 steps), nonlinear E10-10 with its rate-limited
gear, a PD helmsman in the loop and a random yaw-rate disturbance.

- one trial, ``Simulation.step``: against a plain-Python RK4 loop of the same
  equations (a derivative function called four times per step, local floats);
  target >= 1x. Also python-control's ``input_output_response`` on the same closed
  loop, for scale.
- ``BatchSimulation.step`` at 100 and 10,000 trials: against a numpy RK4 written
  directly with preallocated buffers and in-place operations on (state, trials)
  blocks; target >= 0.8x at 10,000.
Medians of BENCH_CORE_REPEAT (default 5) runs.
"""
import os
import statistics
import time

import numpy as np

from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.core import BatchSimulation, Simulation, model_params

DT, N_STEPS = 0.05, 12_000
KP, TD = 2.0, 20.0
REPEAT = int(os.environ.get("BENCH_CORE_REPEAT", "5"))


def median_time(fn, repeat=REPEAT) -> float:
    return statistics.median(fn() for _ in range(repeat))


def python_control_baseline(ship, dist):
    import control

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


def plain_python_rk4(ship, dist):
    """The baseline of the per-step API: RK4 in plain Python on local floats."""
    K, T1, T2, T3, alpha, TE, rate = model_params(ship, DT)
    lim = ship.rudder_max

    def f(r, z, delta, u, d):
        dd = min(max((u - delta) / TE, -rate), rate)
        rd = (z + K * T3 * delta) / (T1 * T2)
        zd = -(T1 + T2) * rd - r - alpha * r ** 3 + K * delta
        return r + d, rd, zd, dd

    psi = r = z = delta = 0.0
    h = 0.5 * DT
    t0 = time.perf_counter()
    for k in range(N_STEPS):
        d = dist[k]
        u = max(-lim, min(lim, -KP * (psi + TD * (r + d))))
        a1, b1, c1, e1 = f(r, z, delta, u, d)
        a2, b2, c2, e2 = f(r + h * b1, z + h * c1, delta + h * e1, u, d)
        a3, b3, c3, e3 = f(r + h * b2, z + h * c2, delta + h * e2, u, d)
        a4, b4, c4, e4 = f(r + DT * b3, z + DT * c3, delta + DT * e3, u, d)
        psi += DT / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        r += DT / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
        z += DT / 6 * (c1 + 2 * c2 + 2 * c3 + c4)
        delta += DT / 6 * (e1 + 2 * e2 + 2 * e3 + e4)
    return time.perf_counter() - t0


def ours_single(ship, dist):
    sim = Simulation(ship, DT)
    s = sim.state
    step = sim.step
    t0 = time.perf_counter()
    for k in range(N_STEPS):
        s = step(-KP * (s.psi + TD * (s.r + s.disturbance)), dist[k])
    return time.perf_counter() - t0


def numpy_inplace_rk4(ship, rows):
    """The baseline of the batched core: the same equations in numpy, every
    intermediate in a buffer allocated once, RK4 stages on (state, trials) blocks."""
    K, T1, T2, T3, alpha, TE, rate = model_params(ship, DT)
    lim = ship.rudder_max
    n = rows.shape[1]
    x = np.zeros((4, n))
    k = np.empty((4, 4, n))
    xs, tmp, u, t1 = np.empty((3, n)), np.empty((3, n)), np.empty(n), np.empty(n)

    def f(s, d, out):
        r, z, e = s
        np.subtract(u, e, out=out[3])
        out[3] /= TE
        np.clip(out[3], -rate, rate, out=out[3])
        np.multiply(K * T3, e, out=out[1])
        out[1] += z
        out[1] /= T1 * T2
        np.multiply(-(T1 + T2), out[1], out=out[2])
        out[2] -= r
        np.multiply(r, r, out=t1)
        np.multiply(t1, r, out=t1)
        np.multiply(alpha, t1, out=t1)
        out[2] -= t1
        np.multiply(K, e, out=t1)
        out[2] += t1
        np.add(r, d, out=out[0])

    t0 = time.perf_counter()
    for step in range(N_STEPS):
        d = rows[step]
        pd_command(x[0], x[1], d, u)
        np.clip(u, -lim, lim, out=u)
        f(x[1:], d, k[0])
        for j, w in ((1, 0.5 * DT), (2, 0.5 * DT), (3, DT)):
            np.multiply(w, k[j - 1, 1:], out=tmp)
            np.add(x[1:], tmp, out=xs)
            f(xs, d, k[j])
        k[1] *= 2.0
        k[2] *= 2.0
        k[0] += k[1]
        k[0] += k[2]
        k[0] += k[3]
        k[0] *= DT / 6
        x += k[0]
    return time.perf_counter() - t0


def pd_command(psi, r, d, out):
    """-Kp (psi + TD (r + d)) into ``out``, in place (the same helmsman for both)."""
    np.add(r, d, out=out)
    out *= TD
    out += psi
    out *= -KP


def ours_batch(ship, rows):
    n = rows.shape[1]
    sim = BatchSimulation(ship, n, DT)
    s = sim.state
    step = sim.step
    cmd = np.empty(n)
    t0 = time.perf_counter()
    for k in range(N_STEPS):
        d = rows[k]
        pd_command(s.psi, s.r, d, cmd)
        s = step(cmd, d)
    return time.perf_counter() - t0


def main():
    ship = load_ship("E10-10")
    rng = np.random.default_rng(0)
    one = rng.normal(0, 0.002, N_STEPS)
    base_s = python_control_baseline(ship, one)
    print(f"python-control input_output_response, 1 trial: {N_STEPS / base_s:,.0f} "
          f"trial-steps/s (for scale)")
    floats = one.tolist()
    plain = N_STEPS / median_time(lambda: plain_python_rk4(ship, floats))
    ours = N_STEPS / median_time(lambda: ours_single(ship, floats))
    verdict = "meets" if ours >= plain else "misses"
    print(f"1 trial: plain-Python RK4 {plain:,.0f} steps/s; Simulation.step {ours:,.0f} "
          f"steps/s: {ours / plain:.2f}x ({verdict} >= 1x; {ours * base_s / N_STEPS:.0f}x "
          f"python-control)")
    for n in (100, 10_000):
        rows = rng.normal(0, 0.002, (N_STEPS, n))     # contiguous rows: step k is rows[k]
        repeat = REPEAT if n <= 100 else max(1, REPEAT // 2)
        base = n * N_STEPS / median_time(lambda: numpy_inplace_rk4(ship, rows), repeat)
        ours = n * N_STEPS / median_time(lambda: ours_batch(ship, rows), repeat)
        verdict = ("meets" if ours >= 0.8 * base else "misses") if n == 10_000 else "no target"
        print(f"{n:6d} trials: numpy in-place RK4 {base:12,.0f} trial-steps/s; "
              f"BatchSimulation.step {ours:12,.0f}: {ours / base:.2f}x ({verdict}"
              f"{' >= 0.8x' if n == 10_000 else ''})")


if __name__ == "__main__":
    main()
