"""The fixed-step core against python-control, its limits, batch and determinism."""
from dataclasses import replace

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.ship_response import plant_tf
from shipdata.ships import load_ship
from sim.core import BatchSimulation, Simulation
from sim.units import DEG


def linear(ship):
    """alpha = 0 and a rate limit that never binds."""
    return replace(ship, alpha=0.0, rate_max=10.0)


@pytest.mark.parametrize("name", ["E10-10", "D25-0", "A10-4"])
def test_linear_step_matches_python_control(name):
    ship = linear(load_ship(name))
    sim = Simulation(ship, dt=0.05)
    n = 1200
    psi = np.array([0.0] + [sim.step(1 * DEG).psi for _ in range(n)])
    t = np.arange(n + 1) * 0.05
    ref = control.forced_response(plant_tf(ship), T=t, U=np.full(n + 1, 1 * DEG)).outputs
    scale = max(1e-3, np.max(np.abs(ref)))
    assert np.max(np.abs(psi - ref)) / scale < 1e-5


def test_linear_frequency_response_matches_python_control():
    ship = linear(load_ship("S10-0"))
    dt, w = 0.05, 0.2
    n = int(round(20 * 2 * np.pi / w / dt))
    t = np.arange(1, n + 1) * dt
    sim = Simulation(ship, dt)
    r = np.array([sim.step(1 * DEG * np.sin(w * (k * dt))).r for k in range(n)])
    # fit the last 5 periods: r ~ a sin(w t) + b cos(w t)
    m = t > t[-1] - 5 * 2 * np.pi / w
    A = np.column_stack([np.sin(w * (t[m] - dt)), np.cos(w * (t[m] - dt))])
    a, b = np.linalg.lstsq(A, r[m], rcond=None)[0]
    ratio = complex(a, b) / (1 * DEG)       # r / delta*  at frequency w
    ref = control.evalfr(plant_tf(ship) * control.tf([1, 0], [1]), 1j * w)
    assert abs(ratio) == pytest.approx(abs(ref), rel=2e-3)
    assert np.angle(ratio / ref) == pytest.approx(0.0, abs=0.5 * w * dt + 2e-3)


@settings(max_examples=30, deadline=None)
@given(cmds=st.lists(st.floats(-60, 60), min_size=20, max_size=200),
       name=st.sampled_from(["E10-10", "D5-5'", "A40-20"]))
def test_rate_and_rudder_limits_hold_every_step(cmds, name):
    ship = load_ship(name)
    sim = Simulation(ship)
    prev = 0.0
    for c in cmds:
        for _ in range(5):
            s = sim.step(c * DEG, 0.0)
            assert abs(s.delta) <= ship.rudder_max + 1e-12
            assert abs(s.delta_cmd) <= ship.rudder_max
            assert abs(s.delta - prev) <= ship.rate_max_eff * sim.dt * (1 + 1e-12)
            prev = s.delta


def test_batch_equals_per_step_trial_by_trial():
    ships = [load_ship(n) for n in ["E10-10", "D5-5", "A40-4", "S10-0"]]
    rng = np.random.default_rng(7)
    n = 1500
    helm = rng.normal(0, 15 * DEG, (4, n))
    dist = rng.normal(0, 0.003, (4, n))
    out = BatchSimulation(ships).run(n, helm=helm, disturbance=dist)
    for i, ship in enumerate(ships):
        sim = Simulation(ship)
        states = [sim.step(helm[i, k], dist[i, k]) for k in range(n)]
        for field in ("psi", "r", "delta", "delta_cmd"):
            assert np.array_equal(out[field][i, 1:], [getattr(s, field) for s in states])


def test_closed_loop_batch_controller_and_determinism():
    ship = load_ship("E10-10")
    rng = np.random.default_rng(3)
    dist = rng.normal(0, 0.002, (10, 3000))

    def pd(state):
        return -2.0 * (state.psi + 20.0 * (state.r + state.disturbance))

    a = BatchSimulation(ship, 10).run(3000, controller=pd, disturbance=dist)
    b = BatchSimulation(ship, 10).run(3000, controller=pd, disturbance=dist)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert np.max(np.abs(a["psi"])) < 10 * DEG        # the PD loop keeps the course


def test_unstable_ship_diverges_open_loop():
    ship = load_ship("E10-10")
    sim = Simulation(ship)
    for k in range(6000):
        s = sim.step(0.5 * DEG if k < 20 else 0.0)
    # with the rudder amidships it settles in a steady turn on the loop's branch:
    # r + alpha r^3 = 0  ->  |r| = sqrt(-1/alpha)  (AII.1)
    assert abs(s.r) == pytest.approx((-1 / ship.alpha) ** 0.5, rel=1e-3)


def test_bad_dt_is_refused():
    with pytest.raises(ValueError, match="dt"):
        Simulation(load_ship("E10-10"), dt=0.0)
