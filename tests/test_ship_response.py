"""Frequency response of ship + gear (2.1)-(2.2) and the phase compensation angle."""
import control
import numpy as np
import pytest

from shiphandling.analysis.ship_response import plant_tf
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.frequency import phase_compensation, plant_phase, plant_response
from shiphandling.sim.units import DEG

# Table 2.2, last column, magnitude (the A40 signs are discussed in the seed README).
TABLE_2_2 = {"A10-4": 6.07, "A10-10": 13.87, "A10-20": 22.17,
             "A40-4": 11.52, "A40-10": 6.13, "A40-20": 0.06}


@pytest.mark.parametrize("name,theta", TABLE_2_2.items())
def test_theta_c_table_2_2(name, theta):
    pc = phase_compensation(load_ship(name))
    assert abs(abs(pc.theta_c / DEG) - theta) < 0.1


def test_a10_needs_lead_a40_does_not():
    assert phase_compensation(load_ship("A10-10")).theta_c < 0
    assert phase_compensation(load_ship("A40-4")).theta_c > 0


@pytest.mark.parametrize("name", ["E10-10", "A40-4", "D25-0", "D5-5'"])
def test_phase_matches_python_control(name):
    ship = load_ship(name)
    w = np.logspace(-3, 1, 200)
    resp = control.frequency_response(plant_tf(ship), w)
    ours = plant_phase(ship, w)
    diff = np.angle(np.exp(1j * (ours - np.asarray(resp.phase).ravel())))
    assert np.max(np.abs(diff)) < 1e-9
    gain = np.abs(ship.K) * np.abs(1 + 1j * w * ship.T3) / (
        w * np.abs(1 + 1j * w * ship.T1) * np.abs(1 + 1j * w * ship.T2)
        * np.abs(1 + 1j * w * ship.TE_eff))
    np.testing.assert_allclose(np.asarray(resp.magnitude).ravel(), gain, rtol=1e-10)


def test_unstable_phase_starts_at_minus_270():
    ship = load_ship("E10-10")
    assert plant_phase(ship, 1e-7, gear=False) / DEG == pytest.approx(-270, abs=1e-3)
    assert plant_phase(ship, 1e4, gear=False) / DEG == pytest.approx(-180, abs=0.1)


def test_theta_c_is_the_maximum_over_band():
    ship = load_ship("D10-10")
    pc = phase_compensation(ship, band=0.4)
    w = np.linspace(1e-4, 0.4, 200001)
    assert pc.theta_c == pytest.approx(np.max(plant_phase(ship, w)) + np.pi, abs=1e-8)
    assert 0 < pc.omega <= 0.4


def test_faster_gear_reduces_required_lead():
    """Ch. 2.5: halving TE (D5-5') roughly halves the lead D5-5 needs."""
    full = phase_compensation(load_ship("D5-5")).theta_c
    fast = phase_compensation(load_ship("D5-5'")).theta_c
    assert 0.4 < fast / full < 0.6


@pytest.mark.parametrize("name", ["E10-10", "S10-0"])
def test_numpy_plant_response_matches_python_control(name):
    ship = load_ship(name)
    w = np.logspace(-3, 1, 50)
    ref = np.array([control.evalfr(plant_tf(ship), 1j * x) for x in w])
    np.testing.assert_allclose(plant_response(ship, w), ref, rtol=1e-12)
