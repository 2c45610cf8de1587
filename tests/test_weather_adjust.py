"""Weather-adjust nonlinearities (ch. 5): describing functions against python-control and
harmonic balance, steering reduction, Kochenburger vs time domain, the seed's findings."""
import json

import control
import numpy as np
import pytest
from helpers import run_cli

from shiphandling.analysis.autopilot.check_weather_adjust import simulate_oscillation
from shiphandling.analysis.autopilot.weather_adjust_loss import (
    backlash_reduction_seed,
    describing_function_of,
    dual_input_df,
    kochenburger,
    numeric_df,
    oscillation_grid,
    steering_reduction,
)
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.controllers import Observation
from shiphandling.sim.operator_params import AutopilotParams, make_operator
from shiphandling.sim.units import DEG
from shiphandling.sim.weather_adjust import Backlash, DeadBand, DualGain

AMPS = [1.2, 1.5, 2.0, 3.0, 5.0, 10.0]


@pytest.mark.parametrize("element,kind", [(DeadBand(1.0), "deadband"), (DualGain(1.0, 0.1), "dualgain")])
def test_static_dfs_agree_with_python_control_and_harmonic_balance(element, kind):
    ref = control.describing_function(lambda x: element(x), AMPS, num_points=2000)
    ours = describing_function_of(kind, np.array(AMPS))
    np.testing.assert_allclose(ours, np.real(ref), atol=2e-3)
    for X in AMPS:
        # the dual gain jumps at |x| = a: sampling the jump costs ~1e-3
        assert abs(numeric_df(element, X) - describing_function_of(kind, X)) < 1e-3


def test_backlash_df_agrees_with_python_control_hysteresis_block():
    ours = describing_function_of("backlash", np.array(AMPS))
    ref = control.describing_function(control.friction_backlash_nonlinearity(2.0), AMPS)
    np.testing.assert_allclose(ours, ref, atol=1e-6)
    for X in AMPS:
        assert abs(numeric_df(Backlash(1.0), X) - describing_function_of("backlash", X)) < 1e-5
    assert np.all(np.imag(ours) < 0)                                   # a phase lag


def test_steering_reduction_formulas_match_simulated_sinusoids():
    th = np.linspace(0, 8 * np.pi, 40000, endpoint=False)
    for r in (0.1, 0.25, 0.6):
        for el, kind in ((DeadBand(r), "deadband"), (Backlash(r), "backlash"),
                         (DualGain(r, 0.1), "dualgain")):
            el.reset()
            y = np.array([el(v) for v in np.sin(th)])
            assert np.mean(y[-10000:] ** 2) / 0.5 == pytest.approx(
                float(steering_reduction(kind, r)), abs=2e-4)


def test_dead_band_at_quarter_amplitude_halves_steering_and_ordering():
    assert steering_reduction("deadband", 0.25) == pytest.approx(0.5, abs=0.03)
    for r in (0.1, 0.2, 0.3, 0.4):
        assert steering_reduction("deadband", r) < steering_reduction("backlash", r) \
            < steering_reduction("dualgain", r)
    # the seed's printed (5.11) reduces more than a simulated backlash does (noted)
    assert backlash_reduction_seed(0.25) < steering_reduction("backlash", 0.25) - 0.2


def test_dual_input_df_linearises_the_dead_band():
    f = DeadBand(1.0)
    n0 = dual_input_df(f, [2.0], 0.0)[0]
    n1 = dual_input_df(f, [2.0], 1.5)[0]
    ng = dual_input_df(f, [2.0], 1.5, gaussian=True)[0]
    assert n0 == pytest.approx(describing_function_of("deadband", 2.0), abs=1e-3)
    assert n0 < n1 < 1 and n0 < ng < 1                 # fast input makes it more linear


def test_kochenburger_against_time_domain():
    """E10-10, Kp = 1 (ch. 5.3). Measured: dead band TD 10 s within 6%, backlash within 3%
    for TD 10-50 s; the seed reports simulated amplitudes a little below the DF method."""
    ship = load_ship("E10-10")
    sim = {k: simulate_oscillation(ship, k, 1 * DEG, 1.0, [10.0, 20.0, 50.0], duration_s=3000)
           for k in ("deadband", "backlash", "dualgain")}
    pred = {k: [kochenburger(k, 1.0, td, ship, 1 * DEG) for td in (10.0, 20.0, 50.0)] for k in sim}
    assert sim["deadband"]["x0"][0] == pytest.approx(pred["deadband"][0].x0, rel=0.07)
    assert sim["deadband"]["omega0"][0] == pytest.approx(pred["deadband"][0].omega0, rel=0.05)
    for i in range(3):
        assert sim["backlash"]["x0"][i] == pytest.approx(pred["backlash"][i].x0, rel=0.05)
    assert sim["backlash"]["omega0"][0] == pytest.approx(pred["backlash"][0].omega0, rel=0.05)
    # a dual gain oscillates least
    for i in range(3):
        amp = {k: sim[k]["x0"][i] for k in sim}
        assert amp["dualgain"] < amp["deadband"] and amp["dualgain"] < amp["backlash"]


def test_backlash_makes_a_stable_ship_oscillate():
    ship = load_ship("S10-0")
    assert not kochenburger("deadband", 3.0, 0.0, ship, 1 * DEG).exists
    osc = kochenburger("backlash", 3.0, 0.0, ship, 1 * DEG)
    assert osc.exists
    sim = simulate_oscillation(ship, "backlash", 1 * DEG, 3.0, [0.0], duration_s=2000)
    assert sim["oscillates"][0] and sim["x0"][0] == pytest.approx(osc.x0, rel=0.05)
    lin = simulate_oscillation(ship, "dualgain", 1e-6, 3.0, [0.0], duration_s=2000)
    assert lin["psi_rms_deg"][0] < 1e-3                     # without the backlash it settles


def test_oscillation_grid_equals_pointwise():
    ship = load_ship("E10-10")
    Kp, TD = np.meshgrid([0.5, 1.0, 2.0], [10.0, 20.0, 40.0], indexing="ij")
    g = oscillation_grid("deadband", Kp, TD, ship, 1 * DEG)
    for i in np.ndindex(Kp.shape):
        p = kochenburger("deadband", Kp[i], TD[i], ship, 1 * DEG)
        assert p.exists == bool(g["exists"][i])
        if p.exists:
            assert g["x0"][i] == pytest.approx(p.x0)


def test_autopilot_with_weather_adjust_in_the_controller():
    ship = load_ship("E10-10")
    op = make_operator(AutopilotParams(Kp=1.0, TD_s=20.0, weather_adjust="deadband",
                                       wa_width_rad=2 * DEG), ship)
    assert op.command(Observation(0, 0.0, 1 * DEG, 0.0, 0.0)) == 0.0       # inside the band
    assert op.command(Observation(0, 0.0, 5 * DEG, 0.0, 0.0)) == pytest.approx(3 * DEG)
    assert op.params()["weather_adjust"] == {"kind": "deadband", "a": 2 * DEG}


def test_cli_oscillation_and_map(tmp_path):
    p = run_cli("autopilot", "oscillation", "--ship", "E10-10", "--nonlinearity", "deadband",
                "--width", "1", "--td", "10,20", "--json")
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    assert rows[0]["exists"] and rows[0]["x0"] > rows[1]["x0"] > 1
    assert rows[0]["J_0_percent"] > rows[1]["J_0_percent"]
    assert rows[0]["J_NL_percent"] == pytest.approx(rows[0]["J_0_percent"] + rows[0]["J_N_percent"])
    m = run_cli("autopilot", "map", "--n", "30", "--weather-adjust", "deadband", "--out",
                tmp_path / "m.png")
    assert m.returncode == 0 and (tmp_path / "m.png").exists()
    bad = run_cli("autopilot", "oscillation", "--nonlinearity", "deadband", "--width", "0")
    assert bad.returncode == 2 and "--width" in bad.stderr


def test_nonlinear_power_loss_prediction_against_simulation():
    """J_NL = J_0 + J_N (5.27) against the simulated loop (E10-10, Kp = 1, dead band 1 deg,
    standard sea; r'^2 from the full rate, as ch. 5.3). Measured: within 10% at TD = 20 and
    50 s; at TD = 10 s the simulation is lower (the waves shrink the oscillation, the
    dual-input effect; the seed also finds its largest error there)."""
    from shiphandling.analysis.autopilot.check_weather_adjust import simulate_loop_mean_squares
    from shiphandling.analysis.autopilot.power_loss import frequency_grid, mean_squares, weights_for_ship
    from shiphandling.analysis.autopilot.weather_adjust_loss import oscillation_loss, reduced_loss
    from shiphandling.shipdata.seas import load_sea
    from shiphandling.sim.disturbance import random_phase_series, yaw_disturbance_spectrum

    ship = load_ship("E10-10")
    w = weights_for_ship(ship)
    sp = yaw_disturbance_spectrum(ship, load_sea("standard"))
    dist = random_phase_series(sp, 2400, 0.05, np.random.default_rng(0), n_series=2)
    g = frequency_grid(sp, wave_cutoff=1e9)
    gw = frequency_grid(sp, wave_cutoff=1e9, include_wind=False)
    ww = float((gw.omega * gw.total).sum() / gw.total.sum())
    a = 1 * DEG
    ratio = {}
    for TD in (10.0, 20.0, 50.0):
        s = simulate_loop_mean_squares(ship, "deadband", a, 1.0, TD, dist)
        J_sim = w.l1 * s["psi2"] + w.l2 * s["delta2"] + w.l3 * s["r2"]
        osc = kochenburger("deadband", 1.0, TD, ship, a)
        J0 = float(oscillation_loss(osc.x0, osc.omega0, osc.N0, 1.0, TD, a, ship, w))
        psi2, d2, r2 = (float(v) for v in mean_squares(1.0, TD, ship, g))
        d2w = float(mean_squares(1.0, TD, ship, gw)[1])
        JN = float(reduced_loss("deadband", a, psi2, d2, r2, d2w, ww, ship, w))
        ratio[TD] = J_sim / (J0 + JN)
        assert JN <= w.l1 * psi2 + w.l2 * d2 + w.l3 * r2      # the weather adjust saves steering
    assert abs(ratio[20.0] - 1) < 0.1 and abs(ratio[50.0] - 1) < 0.1
    assert ratio[10.0] < 1


def test_interference_term_of_5_33():
    from shiphandling.analysis.autopilot.check_weather_adjust import interference_corrected

    t = np.linspace(0, 2000, 200001)
    w0 = 0.05
    A = 0.8 * np.sin(w0 * t) + 0.5 * np.sin(0.31 * t + 1)     # wind-induced motion, a line at w0
    B = 1.2 * np.sin(w0 * t)                                   # the oscillation, in phase
    ms = lambda x: float(np.mean(x**2))  # noqa: E731
    corrected = interference_corrected(ms(A + B), ms(A), 0.8**2 / 2, ms(B))
    assert corrected == pytest.approx(ms(B), rel=1e-2)
    naive = ms(A + B) - ms(A)
    assert naive > 1.5 * ms(B)                                  # the uncorrected estimate is inflated
    it = interference_corrected(ms(A + B), ms(A), 0.8**2 / 2, 2 * ms(B), iterate=True)
    assert it == pytest.approx(ms(B), rel=1e-2)
