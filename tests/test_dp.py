"""The DP plant and automatic DP: the controller holds station with every allocator
in calm and moderate weather (stated tolerance: over the second half of 15 min
from a 3.6 m / 5 deg offset, rms position offset < 0.5 m, largest < 1 m, rms
heading offset < 1 deg); actual azimuths stay in their sectors; determinism."""
import math

import numpy as np
import pytest

from shiphandling.shipdata.dp import load_dp_layout, load_layout, load_weather
from shiphandling.sim.dp.allocation import make_allocator
from shiphandling.sim.dp.plant import run_dp

LAYOUT = load_dp_layout("dp60")
ENVS = {"calm": load_weather("calm"), "moderate": load_weather("moderate")}
DT = 0.1
"""The step these 15-minute checks run at: twice a trial's (sim.core.DEFAULT_DT, run_dp's
default), which halves their time; test_dp_trials holds run_dp at a trial's step."""


def test_dp60_layout_is_table_1_scaled_to_the_vessel():
    table1 = load_layout()
    for t, u in zip(LAYOUT.thrusters, table1.thrusters):
        assert (t.x, t.y) == pytest.approx((u.x * 25, u.y * 6)) and t.center == pytest.approx(u.center)
METHODS = [("conventional", 90), ("qp", 60), ("explicit", 60), ("explicit", 90)]


@pytest.mark.parametrize("env", list(ENVS))
@pytest.mark.parametrize("method,theta", METHODS)
def test_automatic_dp_holds_station(env, method, theta):
    alloc = make_allocator(method, LAYOUT.with_theta_max(math.radians(theta)))
    r = run_dp(alloc, ENVS[env], 900.0, dt=DT, eta0=(3.0, -2.0, math.radians(5)))
    late = slice(r.t.size // 2, None)
    pos = r.position_error((0, 0, 0))[late]
    hdg = r.heading_error_deg((0, 0, 0))[late]
    assert np.sqrt(np.mean(pos**2)) < 0.5 and pos.max() < 1.0          # metres
    assert np.sqrt(np.mean(hdg**2)) < 1.0                               # degrees
    if method != "conventional":
        centers = np.array([t.center for t in LAYOUT.thrusters])
        rel = np.degrees(np.angle(np.exp(1j * (r.angle - centers))))
        assert np.abs(rel).max() <= theta + 1e-6                      # actual azimuths in sector


def test_conventional_allocation_slews_more_in_calm_weather():
    """The paper's motivation: unconstrained azimuths flip often in weak disturbances."""
    conv = run_dp(make_allocator("conventional", LAYOUT), ENVS["calm"], 900.0, dt=DT,
                  eta0=(3.0, -2.0, 0.1))
    sect = run_dp(make_allocator("explicit", LAYOUT.with_theta_max(math.radians(60))),
                  ENVS["calm"], 900.0, dt=DT, eta0=(3.0, -2.0, 0.1))
    assert conv.time_at_slew_limit_s() > 3 * sect.time_at_slew_limit_s()


def test_dp_run_is_deterministic():
    alloc = make_allocator("explicit", LAYOUT.with_theta_max(math.radians(60)))
    a = run_dp(alloc, ENVS["moderate"], 120.0, seed=4)
    b = run_dp(alloc, ENVS["moderate"], 120.0, seed=4)
    assert np.array_equal(a.eta, b.eta) and np.array_equal(a.thrust, b.thrust)


def test_current_variation_is_a_stationary_first_order_process():
    """Gauss-Markov current: the mean and rms as configured, autocorrelation exp(-lag/T)."""
    from shiphandling.sim.dp.vessel import Environment, current_series

    env = Environment(current_mps=0.3, current_variation_mps=0.05, current_time_s=30.0)
    rng = np.random.default_rng(3)
    x = np.array([current_series(env, 600.0, 0.5, rng) for _ in range(400)]) - 0.3
    assert np.mean(x) == pytest.approx(0.0, abs=0.002)
    assert np.std(x[:, 0]) == pytest.approx(0.05, rel=0.1)          # stationary from the start
    assert np.std(x[:, -1]) == pytest.approx(0.05, rel=0.1)
    lag = 60                                                        # 30 s = one time constant
    r = np.mean(x[:, :-lag] * x[:, lag:]) / np.mean(x**2)
    assert r == pytest.approx(np.exp(-1.0), abs=0.03)
    assert np.all(current_series(Environment(current_mps=0.2), 10.0, 0.5, rng) == 0.2)
