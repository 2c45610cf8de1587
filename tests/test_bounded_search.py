"""sim.bounded_search against scipy.optimize.minimize_scalar(method="bounded"): the same
x and f(x) to the bit, on theta_c's phase curves of every shipped ship and on other
functions; and phase_compensation's theta_c against a dense grid."""
import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from shiphandling.shipdata.ships import all_presets, load_ship
from shiphandling.sim.bounded_search import minimize_bounded
from shiphandling.sim.frequency import phase_compensation, plant_phase


def _scipy(f, lo, hi, xatol):
    r = minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": xatol})
    return r.x, r.fun


def _same(a, b) -> bool:
    return np.array_equal(np.array(a, float).view(np.int64), np.array(b, float).view(np.int64))


@pytest.mark.parametrize("name", [s.name for s in all_presets()])
def test_the_phase_peak_search_equals_scipy_to_the_bit(name):
    ship = load_ship(name)
    grid = np.logspace(np.log10(0.4) - 3, np.log10(0.4), 4000)
    ph = plant_phase(ship, grid)
    k = int(np.clip(np.argmax(ph), 1, grid.size - 2))
    f = lambda w: -plant_phase(ship, w)        # noqa: E731
    assert _same(minimize_bounded(f, grid[k - 1], grid[k + 1], 1e-10),
                 _scipy(f, grid[k - 1], grid[k + 1], 1e-10))


def test_other_functions_and_tolerances_equal_scipy_to_the_bit():
    rng = np.random.default_rng(3)
    for _ in range(300):
        c, w, lo = rng.normal(), rng.uniform(0.1, 5), rng.uniform(-5, 5)
        hi = lo + rng.uniform(1e-6, 10)
        f = lambda x: math.sin(w * x) + c * (x - lo) ** 2        # noqa: E731
        tol = float(10.0 ** rng.integers(-12, -3))
        assert _same(minimize_bounded(f, lo, hi, tol), _scipy(f, lo, hi, tol))
    with pytest.raises(ValueError, match="bounds"):
        minimize_bounded(abs, 1.0, 0.0)


def test_theta_c_is_the_peak_of_the_phase():
    for name in ("E10-10", "A40-4", "D25-0", "S10-0"):
        ship = load_ship(name)
        pc = phase_compensation(ship)
        dense = np.linspace(max(pc.omega * 0.9, 0.4e-3), min(pc.omega * 1.1, 0.4), 200_001)
        assert pc.theta_c >= np.max(plant_phase(ship, dense)) + np.pi - 1e-12
