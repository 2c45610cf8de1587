"""python-control objects (issue 18 item 4): named transfer functions, the nonlinear
ship + gear as a NonlinearIOSystem that matches the core, and a measured describing
function as FrequencyResponseData whose margin equals the project's."""

from __future__ import annotations

import control
import numpy as np
import pytest

from shiphandling.analysis.control_interop import (
    describing_function_frd,
    measured_loop_frd,
    nonlinear_ship,
    plant_tf,
    ship_tf,
)
from shiphandling.analysis.helmsman.trial import analyze_trial
from shiphandling.experiments.adhoc import single_trial_spec
from shiphandling.experiments.trial_run import run_trial
from shiphandling.experiments.trial_log import read_trial
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.core import Simulation
from shiphandling.sim.frequency import plant_response
from shiphandling.sim.units import DEG


def test_transfer_functions_are_named_and_equal_the_frequency_response():
    ship = load_ship("A10-10")
    g = plant_tf(ship)
    assert g.input_labels == ["delta_cmd"] and g.output_labels == ["psi"]
    assert ship_tf(ship).input_labels == ["delta"]
    w = np.logspace(-2, 0, 20)
    np.testing.assert_allclose(g(1j * w), plant_response(ship, w), rtol=1e-12)


@pytest.mark.parametrize("name", ["A10-10", "D5-25", "E10-10"])
def test_nonlinear_system_reproduces_the_core(name):
    """A 20 deg helm sine drives the gear to its rate limit and the ship round its
    loop; python-control's solve_ivp and the core's RK4 (input held at mid-step) agree
    to within 0.005 deg of heading over two minutes."""
    ship, dt, T = load_ship(name), 0.05, 120.0
    t = np.arange(0.0, T + dt / 2, dt)
    u = lambda tt: 20 * DEG * np.sin(0.15 * tt)  # noqa: E731
    sim = Simulation(ship, dt)
    psi = [0.0] + [sim.step(u(tk + dt / 2), 0.0).psi for tk in t[:-1]]
    tf = np.linspace(0.0, T, 12001)
    res = control.input_output_response(
        nonlinear_ship(ship), tf, [u(tf), np.zeros_like(tf)], X0=[0, 0, 0, 0],
        solve_ivp_kwargs=dict(rtol=1e-10, atol=1e-12, max_step=0.01))
    assert res.output_labels == ["psi", "r", "delta"]
    assert np.max(np.abs(res.outputs[2])) <= ship.rudder_max + 1e-12
    np.testing.assert_allclose(np.interp(t, res.time, res.outputs[0]), psi, atol=0.005 * DEG)


def test_margin_of_the_measured_loop_equals_the_projects(tmp_path):
    spec = single_trial_spec("A10-10", "heavy", 1200.0, seed=4, participant="frd")
    log = read_trial(run_trial(spec, tmp_path)["path"])
    a = analyze_trial(log.frame, spec, log.meta)
    frd = describing_function_frd(a.df)
    assert frd.input_labels == ["e"] and frd.output_labels == ["delta_cmd"]
    loop = measured_loop_frd(a.df, spec.ship)
    gm, pm, wcg, wcp = control.margin(loop)
    assert pm == pytest.approx(a.loop.phase_margin_deg, abs=1.0)
    assert wcp == pytest.approx(a.loop.crossover_rad_s, rel=0.03)
