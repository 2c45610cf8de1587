"""The fixed-step core against python-control, its limits, batch and determinism."""
from dataclasses import replace

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from shiphandling.analysis.ship_response import plant_tf
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.core import BatchSimulation, Simulation
from shiphandling.sim.units import DEG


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


def _reference_rk4(x, u, d, p, dt):
    """The textbook RK4 of sim.core.derivatives on tuples (the form the core had before
    it was written out): the steppers must give these bits."""
    from shiphandling.sim.core import derivatives

    k1 = derivatives(x, u, d, p)
    k2 = derivatives(tuple(a + 0.5 * dt * b for a, b in zip(x, k1)), u, d, p)
    k3 = derivatives(tuple(a + 0.5 * dt * b for a, b in zip(x, k2)), u, d, p)
    k4 = derivatives(tuple(a + dt * b for a, b in zip(x, k3)), u, d, p)
    return tuple(a + dt / 6.0 * (b + 2.0 * c + 2.0 * e + f)
                 for a, b, c, e, f in zip(x, k1, k2, k3, k4))


def _same_bits(a, b) -> bool:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return np.array_equal(a.view(np.int64), b.view(np.int64))


@pytest.mark.parametrize("dt", [0.05, 0.1])
def test_both_steppers_give_the_reference_bits(dt):
    """Simulation.step (floats written out) and BatchSimulation.step (numpy in place, one
    ship and mixed ships) equal the textbook RK4 of the state equations to the bit,
    including signed zeros, through rudder-limit and rate-limit saturation."""
    from shiphandling.sim.core import model_params

    ships = [load_ship(n) for n in ["E10-10", "D5-5", "A40-4", "S10-0"]]
    rng = np.random.default_rng(21)
    n = 800
    helm = rng.normal(0, 40 * DEG, (len(ships), n))       # often beyond the 35 deg limit
    helm[:, ::9], helm[:, ::13] = 0.0, -0.0
    dist = rng.normal(0, 0.004, (len(ships), n))
    same = BatchSimulation(ships[0], 3, dt, psi0=0.2)
    mixed = BatchSimulation(ships, dt=dt, psi0=0.2)
    singles = [Simulation(s, dt, psi0=0.2) for s in ships]
    refs = [(0.2, 0.0, 0.0, 0.0) for _ in ships]
    params = [model_params(s, dt) for s in ships]
    kept, at_rate, at_limit = [], 0, 0
    for k in range(n):
        m = mixed.step(helm[:, k], dist[:, k])
        o = same.step(helm[0, k], dist[0, k])
        kept.append((k, m, m.psi.copy()))
        for j, (sim, ship) in enumerate(zip(singles, ships)):
            u = max(-ship.rudder_max, min(ship.rudder_max, float(helm[j, k])))
            refs[j] = _reference_rk4(refs[j], u, float(dist[j, k]), params[j], dt)
            before = sim.state.delta
            s = sim.step(helm[j, k], dist[j, k])
            at_rate += abs(s.delta - before) >= 0.999 * ship.rate_max_eff * dt
            at_limit += abs(u) == ship.rudder_max
            psi, r, z, delta = refs[j]
            assert _same_bits([s.psi, s.r, s.z, s.delta, s.delta_cmd], [psi, r, z, delta, u])
            assert _same_bits([m.psi[j], m.r[j], m.delta[j], m.delta_cmd[j]], [psi, r, delta, u])
            if j == 0:
                assert all(_same_bits(getattr(o, f), [getattr(s, f)] * 3)
                           for f in ("psi", "r", "delta", "delta_cmd"))
    assert at_rate > 100 and at_limit > 100           # both limits were exercised
    # a returned state is a snapshot: later steps do not change it
    k, m, psi = kept[100]
    assert _same_bits(m.psi, psi)
