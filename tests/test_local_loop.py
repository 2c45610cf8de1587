"""The local polynomial loop estimate (analysis.helmsman.local_loop) on records whose
loop is known exactly: an operator G_H applied to a broadband heading error by
scipy.signal, checked against the crossover, margin and lead that python-control's
``margin`` gives for the same G_H x G_G G_S; a nearly flat loop (what a remnant-driven
helm looks like) reported as not identified; records too short for the
window refused."""
import control
import numpy as np
import pytest
from scipy import signal

from shiphandling.analysis.helmsman.local_loop import MIN_HALF_WIDTH_LINES, local_loop
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.frequency import plant_response

DT = 0.05
SHIP = load_ship("A10-10")
LEAD = ([6.0, 1.0], [0.6, 1.0])       # G_H = Kp (1 + 6 s) / (1 + 0.6 s): a lead operator


def _operator(kp):
    return control.tf([kp * c for c in LEAD[0]], LEAD[1])


def _plant():
    s = control.tf("s")
    return (SHIP.K * (1 + SHIP.T3 * s) / (s * (1 + SHIP.T1 * s) * (1 + SHIP.T2 * s))
            / (1 + SHIP.TE_eff * s))


def _open_loop_record(kp, n=12000, noise=0.0, seed=3):
    """(i, e, d): e broadband, d = G_H e (+ white noise), e its own instrument."""
    rng = np.random.default_rng(seed)
    e = signal.lfilter([1.0], [1.0, -0.95], rng.standard_normal(n)) * 0.01
    num, den = signal.bilinear([kp * c for c in LEAD[0]], LEAD[1], fs=1 / DT)
    d = signal.lfilter(num, den, e) + noise * rng.standard_normal(n)
    return e, e, d


@pytest.mark.parametrize("kp", [3.0, 5.0])
def test_crossover_margin_and_lead_match_python_control(kp):
    """Noiseless: within 0.5 % and 0.3 deg of control.margin's figures, and the
    interval holds them."""
    L = _operator(kp) * _plant()
    _, pm, _, wc = control.margin(L)[:4]
    lead = np.degrees(np.angle(control.evalfr(_operator(kp), 1j * wc)))
    i, e, d = _open_loop_record(kp)
    est = local_loop(i, e, d, DT, SHIP, wc * 1.15, lead)
    assert est is not None and est.identified, est
    assert est.crossover_rad_s == pytest.approx(wc, rel=5e-3)
    assert est.phase_margin_deg == pytest.approx(pm, abs=0.3)
    assert est.helmsman_lead_deg == pytest.approx(lead, abs=0.3)
    lo, hi = est.phase_margin_ci_deg
    assert lo <= pm <= hi
    assert est.loop_slope < -0.5


def test_noise_widens_the_interval_which_still_holds_the_truth():
    """With a white remnant, the margin's interval holds control.margin's value in at
    least 17 of 20 records, and is wider than the noiseless one."""
    kp = 4.0
    _, pm, _, wc = control.margin(_operator(kp) * _plant())[:4]
    inside, widths = [], []
    for seed in range(20):
        est = local_loop(*_open_loop_record(kp, noise=2e-3, seed=seed), DT, SHIP, wc, 30.0)
        lo, hi = est.phase_margin_ci_deg
        inside.append(lo <= pm <= hi)
        widths.append(hi - lo)
    clean = local_loop(*_open_loop_record(kp), DT, SHIP, wc, 30.0).phase_margin_ci_deg
    assert sum(inside) >= 17, inside
    assert np.median(widths) > clean[1] - clean[0]


def _loop_record(slope, w0=0.15, n=12000, seed=1):
    """(i, e, d) of a loop L = -(w0 / omega)^-slope: |L| crosses 1 at w0 with log-log
    slope ``slope``, a margin of 0 at every frequency."""
    rng = np.random.default_rng(seed)
    e = rng.standard_normal(n) * 0.01
    w = 2 * np.pi * np.fft.rfftfreq(n, DT)
    w = np.where(w > 0, w, w[1])
    d = np.fft.irfft(-np.fft.rfft(e) / plant_response(SHIP, w) * (w0 / w) ** -slope, n)
    return e, e, d + 1e-4 * rng.standard_normal(n)


def test_a_nearly_flat_loop_is_not_identified():
    """|L| falling by 0.1 decade per decade with a 0 deg margin, the limit a
    remnant-driven helm drives any estimator to (|L| = 1, L = -1), is reported as not
    identified with the flat slope named, never as a margin of 0 deg; the same margin
    on a loop falling as the crossover model's (-1) is identified, so it is the slope
    that decides."""
    flat = local_loop(*_loop_record(-0.1), DT, SHIP, 0.15, 20.0)
    assert flat is not None and not flat.identified
    assert "falls by only" in flat.reason and flat.loop_slope == pytest.approx(-0.1, abs=0.05)
    steep = local_loop(*_loop_record(-1.0), DT, SHIP, 0.15, 20.0)
    assert steep.identified, steep.reason
    assert steep.phase_margin_deg == pytest.approx(0.0, abs=0.5)
    assert steep.crossover_rad_s == pytest.approx(0.15, rel=5e-3)


def test_a_record_too_short_for_the_window_is_refused():
    n = 2 * (2 * MIN_HALF_WIDTH_LINES + 2)
    x = np.random.default_rng(0).standard_normal(n)
    assert local_loop(x, x, x, DT, SHIP, 0.15, 20.0) is None
    assert local_loop(*_open_loop_record(1.0), DT, SHIP, float("nan"), 20.0) is None


def test_a_window_the_disturbance_never_reaches_gives_no_estimate_rather_than_an_error():
    """A recorded disturbance of zero (calm water, or a channel not logged) leaves the
    local model singular: no estimate, and no LinAlgError for the caller."""
    _, e, d = _open_loop_record(4.0)
    assert local_loop(np.zeros_like(e), e, d, DT, SHIP, 0.15, 30.0) is None


@pytest.mark.parametrize("instrument_share", [0.5, 3.0])
def test_the_reported_variance_matches_the_estimates_spread_over_realisations(instrument_share):
    """Issue 32 item 4: with the regressors fixed and a fresh remnant N each time, the
    estimate's error is (Z^H X)^-1 Z^H N exactly, so its variance over 3000 realisations
    is the reference. The covariance the interval reports (residual divided by its own
    length, n - 2p + ||P||_F^2) matches it within 8 %; the n - p division it replaces
    overstates it several times where the instrument is weak (E = 0.5 I + noise) and is
    right only where it is strong."""
    from shiphandling.analysis.helmsman.local_loop import _iv_fit

    rng = np.random.default_rng(5)
    n, kc, R = 200, 100, 6

    def complex_normal(size):
        return (rng.standard_normal(size) + 1j * rng.standard_normal(size)) / np.sqrt(2)

    I = complex_normal(n)
    E = instrument_share * I + complex_normal(n)
    r = (np.arange(n) - kc) / R
    D = ((1.0 + 0.5j) + 0.2 * r - 0.1j * r**2) * E + 0.3 + 0.1 * r
    g0, var_n_p, var_own = [], [], []
    for _ in range(3000):
        _, g, C, _, shrink = _iv_fit(I, E, D + complex_normal(n), kc, R)
        g0.append(g[0])
        var_n_p.append(C[0, 0].real)
        var_own.append(C[0, 0].real * shrink)
    spread = np.var(g0)
    assert np.mean(var_own) / spread == pytest.approx(1.0, abs=0.08)
    if instrument_share < 1:
        assert np.mean(var_n_p) / spread > 2.0
    else:
        assert np.mean(var_n_p) / spread == pytest.approx(1.0, abs=0.1)
