"""Autopilot linear analysis: Table 4.3, Hurwitz boundary vs poles and phase margin,
frequency-domain vs time-domain mean squares, and the findings of ch. 4.5.2 / 4.6.3."""
import json

import control
import numpy as np
import pytest
from helpers import run_cli

from shiphandling.analysis.autopilot.check_time_domain import simulate_mean_squares
from shiphandling.analysis.autopilot.pid import bech_pid, derivative_phase, phase_lead
from shiphandling.analysis.autopilot.power_loss import (
    Weights,
    WeightsError,
    closed_loop,
    frequency_grid,
    load_weights,
    mean_squares,
    power_loss,
    weights_for_ship,
)
from shiphandling.analysis.autopilot.stability import (
    closed_loop_poles,
    hurwitz_margin,
    hurwitz_stable,
    margin_map,
    td_boundary,
)
from shiphandling.analysis.ship_response import plant_tf
from shiphandling.shipdata.seas import load_sea
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.disturbance import yaw_disturbance_spectrum

TABLE_4_3 = {1: (0, 0), 2: (19.5, 18.4), 3: (30.0, 26.6), 4: (36.9, 31.0), 5: (41.8, 33.7),
             6: (45.6, 35.5), 7: (48.6, 36.9), 8: (51.1, 37.9)}


@pytest.fixture(scope="module")
def e10():
    ship = load_ship("E10-10")
    spectrum = yaw_disturbance_spectrum(ship, load_sea("standard"))
    return ship, spectrum, frequency_grid(spectrum), weights_for_ship(ship)


@pytest.mark.parametrize("kcr,row", TABLE_4_3.items())
def test_table_4_3(kcr, row):
    lead = phase_lead(kcr)
    assert lead.phi_max_deg == pytest.approx(row[0], abs=0.1)
    assert lead.phi_min_deg == pytest.approx(row[1], abs=0.1)
    # against the transfer function itself: max over the band and the band edges
    tau = 10.0
    w = np.geomspace(1 / (kcr * tau), 1 / tau, 20001)
    ph = derivative_phase(w, kcr, tau)
    assert ph.max() == pytest.approx(lead.phi_max_deg, abs=0.01)
    assert ph.min() == pytest.approx(lead.phi_min_deg, abs=0.01)


def test_bech_pid_is_pd_in_the_middle_band():
    """(4.25): Kp = K_R, TD = K_CR tau_CR; with tau_PH large and tau_D small, G_PID ~ PD
    in gain over the derivative band."""
    w = np.array([0.02, 0.05])
    G = bech_pid(1j * w, K_R=2, tau_PH=1e6, K_CR=8, tau_CR=10, tau_D=1e-6)
    pd = 2 * (1 + 1j * w * 80) / (1 + 1j * w * 10)
    np.testing.assert_allclose(G, pd, rtol=1e-3)


def test_hurwitz_agrees_with_poles_and_boundary(e10):
    ship = e10[0]
    rng = np.random.default_rng(0)
    for Kp, TD in zip(rng.uniform(0.1, 4, 300), rng.uniform(0, 80, 300)):
        poles = closed_loop_poles(Kp, TD, ship)
        assert hurwitz_stable(Kp, TD, ship) == (np.max(poles.real) < 0)
    for Kp in (0.5, 1.0, 2.0, 3.0):
        td = float(td_boundary(Kp, ship))
        assert hurwitz_margin(Kp, td, ship) == pytest.approx(0, abs=1e-9)
        assert not hurwitz_stable(Kp, td - 0.01, ship) and hurwitz_stable(Kp, td + 0.01, ship)
        # largest pole real part changes sign there
        assert np.max(closed_loop_poles(Kp, td - 0.01, ship).real) > 0
        assert np.max(closed_loop_poles(Kp, td + 0.01, ship).real) < 0
        # and the phase margin is zero on the boundary
        pm = margin_map(Kp, td, ship, omega=np.geomspace(1e-3, 10, 20000)).phase_margin_deg
        assert float(pm) == pytest.approx(0.0, abs=0.05)


def test_margin_map_matches_python_control(e10):
    ship = e10[0]
    for Kp, TD in ((1.0, 20.0), (2.0, 10.0)):
        mm = margin_map(Kp, TD, ship, omega=np.geomspace(1e-3, 10, 20000))
        L = control.tf([Kp * TD, Kp], [1]) * plant_tf(ship)
        gm, pm, sm, wpc, wgc, wms = control.stability_margins(L)
        assert float(mm.crossover_rad_s) == pytest.approx(wgc, rel=1e-3)
        assert float(mm.phase_margin_deg) == pytest.approx(pm, abs=0.05)


def test_closed_loop_responses_match_python_control(e10):
    ship = e10[0]
    Kp, TD = 1.0, 20.0
    s = control.tf("s")
    G = Kp * (1 + TD * s) * ship.K * (1 + ship.T3 * s) / (
        (1 + ship.TE_eff * s) * (1 + ship.T1 * s) * (1 + ship.T2 * s))
    w = np.array([0.01, 0.1, 0.5])
    H_psi, H_r, H_delta = closed_loop(Kp, TD, ship, w)
    ref = control.feedback(1 / s, G)          # (psi + psi_N) / (s psi_N)
    np.testing.assert_allclose(H_psi, [control.evalfr(ref, 1j * x) for x in w], rtol=1e-9)
    np.testing.assert_allclose(H_r, 1j * w * H_psi, rtol=1e-12)


@pytest.mark.parametrize("sea", ["standard", "wind-only", "waves-only"])
def test_frequency_domain_equals_time_domain(e10, sea):
    ship = e10[0]
    spectrum = yaw_disturbance_spectrum(ship, load_sea(sea))
    grid = frequency_grid(spectrum)
    f = mean_squares(1.0, 20.0, ship, grid)
    t = simulate_mean_squares(ship, spectrum, 1.0, 20.0, duration_s=1800.0, n_trials=8)
    for a, b in zip(t, f):
        assert a == pytest.approx(float(b), rel=0.10)


def test_e10_10_findings_of_ch_4(e10):
    ship, spectrum, grid, w = e10
    TD = np.linspace(0, 80, 321)
    no_wind = frequency_grid(spectrum, include_wind=False)
    for Kp in (0.5, 1.0, 2.0):
        pl = power_loss(Kp, TD, ship, grid, w)
        nw = power_loss(Kp, TD, ship, no_wind, w)
        ok = np.flatnonzero(pl.stable)
        first, best = ok[0], int(np.argmin(pl.J))
        # steep rise towards the stability limit, from the wind ...
        assert pl.J[first] > 1.5 * pl.J[best]
        assert (pl.J[first] - nw.J[first]) > 3 * (pl.J[best] - nw.J[best])
        assert nw.J[first] < 0.75 * pl.J[first]          # most of the rise is the wind's
        # ... slow growth at large TD from wave-induced steering (delta^2 dominates)
        far = np.searchsorted(TD, TD[best] + 30)
        assert pl.J[far] > pl.J[best] and w.l2 * pl.delta2[far] > 0.8 * (pl.J[far])
        # the minimum is on the unstable side of the phase-margin ridge
        mm = margin_map(Kp, TD, ship)
        ridge = int(np.nanargmax(mm.phase_margin_deg))
        assert TD[best] < TD[ridge]
    # at Kp = 0.5 the optimum phase margin is in the seed's 10-30 deg
    pl = power_loss(0.5, TD, ship, grid, w)
    best = int(np.argmin(pl.J))
    assert 10 <= float(margin_map(0.5, TD[best], ship).phase_margin_deg) <= 30
    assert 0.2 < pl.J[best] < 1.0          # 'about 0.5 %' in the seed


def test_weights_and_bad_input(e10):
    assert load_weights("A").l2 == 388 and load_weights("B", schedule=True).l1 == 150
    with pytest.raises(WeightsError, match="unknown hull"):
        load_weights("Z")
    with pytest.raises(WeightsError, match="l2"):
        Weights(50, -1, 1)
    with pytest.raises(WeightsError, match="not an E-series"):
        weights_for_ship(load_ship("A10-10"))


def test_cli_unstable_point_says_so_and_json_units(tmp_path):
    p = run_cli("autopilot", "powerloss", "--ship", "E10-10", "--sea", "standard", "--kp", "1",
                "--td", "2,20", "--json", "--plot", tmp_path / "j.png")
    assert p.returncode == 0, p.stderr
    pts = json.loads(p.stdout)["points"]
    assert pts[0]["stable"] is False and pts[0]["J_percent"] is None
    assert pts[0]["hurwitz_margin"] < 0
    assert pts[1]["stable"] and pts[1]["J_percent"] > 0 and "phase_margin_deg" in pts[1]
    assert (tmp_path / "j.png").read_bytes()[:4] == b"\x89PNG"
    bad = run_cli("autopilot", "powerloss", "--hull", "Z", "--ship", "A10-10")
    assert bad.returncode == 2 and "unknown hull" in bad.stderr
    neg = run_cli("autopilot", "powerloss", "--kp", "-1")
    assert neg.returncode == 2 and "--kp" in neg.stderr
    pid = run_cli("autopilot", "pid", "--kcr", "2,8", "--json")
    assert [round(r["phi_max_deg"], 1) for r in json.loads(pid.stdout)] == [19.5, 51.1]
    m = run_cli("autopilot", "map", "--n", "30", "--out", tmp_path / "m.png")
    assert m.returncode == 0 and "minimum J" in m.stdout
