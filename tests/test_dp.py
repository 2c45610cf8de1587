"""Groundwork for the DP station (issue 10): automatic DP holds station with every
allocator; sectors hold at the actual azimuths; determinism."""
import math
from dataclasses import replace

import numpy as np
import pytest

from sim.allocation import make_allocator
from sim.dp import run_dp
from sim.thrusters import ThrusterLayout, load_layout
from sim.vessel import Environment

LAYOUT = ThrusterLayout(tuple(replace(t, x=t.x * 25, y=t.y * 6) for t in load_layout().thrusters),
                        "Table 1 scaled to a 60 m vessel")
ENVS = {"calm": Environment(),
        "moderate": Environment(wind_mps=10, wind_from_deg=30, current_mps=0.3, current_to_deg=100)}
METHODS = [("conventional", 90), ("qp", 60), ("explicit", 60), ("explicit", 90)]


@pytest.mark.parametrize("env", list(ENVS))
@pytest.mark.parametrize("method,theta", METHODS)
def test_automatic_dp_holds_station(env, method, theta):
    alloc = make_allocator(method, LAYOUT.with_theta_max(math.radians(theta)))
    r = run_dp(alloc, ENVS[env], 900.0, eta0=(3.0, -2.0, math.radians(5)))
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
    conv = run_dp(make_allocator("conventional", LAYOUT), ENVS["calm"], 900.0,
                  eta0=(3.0, -2.0, 0.1))
    sect = run_dp(make_allocator("explicit", LAYOUT.with_theta_max(math.radians(60))),
                  ENVS["calm"], 900.0, eta0=(3.0, -2.0, 0.1))
    assert conv.time_at_slew_limit_s() > 3 * sect.time_at_slew_limit_s()


def test_dp_run_is_deterministic():
    alloc = make_allocator("explicit", LAYOUT.with_theta_max(math.radians(60)))
    a = run_dp(alloc, ENVS["moderate"], 120.0, seed=4)
    b = run_dp(alloc, ENVS["moderate"], 120.0, seed=4)
    assert np.array_equal(a.eta, b.eta) and np.array_equal(a.thrust, b.thrust)
