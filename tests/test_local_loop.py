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


def _local_loop_record(rng, cubic=0.0, remnant=0.15, n=10800, wc=0.15):
    """(i, e, d, truth) of a record whose G_H is a polynomial in frequency around ``wc``,
    where |G_H G_G G_S| = 1 with a 30 deg margin; exactly quadratic with ``cubic`` 0, so
    that the local model holds with no approximation. e = i + a part the remnant N (rms
    ``remnant`` of |G_H| at wc) drives, as in a closed loop, so that only the instrument
    gives an unbiased fit; d = G_H e + N. truth = (omega_c, margin deg, lead deg)."""
    w = 2 * np.pi * np.fft.rfftfreq(n, DT)

    def complex_normal():
        return (rng.standard_normal(w.size) + 1j * rng.standard_normal(w.size)) / np.sqrt(2)

    plant = plant_response(SHIP, wc)
    g0 = np.exp(1j * (np.radians(30.0 - 180.0) - np.angle(plant))) / abs(plant)
    x = (w - wc) / wc
    G = g0 * (1 + (0.4 + 0.3j) * x - (0.2 - 0.1j) * x ** 2 + cubic * x ** 3)
    i_f = complex_normal()
    N = remnant * abs(g0) * complex_normal()
    e_f = i_f + 0.4 * N / abs(g0)
    i, e, d = (np.fft.irfft(z, n) for z in (i_f, e_f, G * e_f + N))
    return i, e, d, (wc, 30.0, np.degrees(np.angle(g0)))


def _coverage_over_records(rng, records, **record):
    """(coverage of crossover, margin and lead, margin errors, share of records reported
    from the cubic) over ``records`` identified records of _local_loop_record."""
    hits, errors, cubic = np.zeros(3), [], 0
    for _ in range(records):
        i, e, d, truth = _local_loop_record(rng, **record)
        est = local_loop(i, e, d, DT, SHIP, truth[0] * 1.05, truth[2])
        if est is None or not est.identified:
            continue
        cis = (est.crossover_ci_rad_s, est.phase_margin_ci_deg, est.helmsman_lead_ci_deg)
        hits += [lo <= t <= hi for (lo, hi), t in zip(cis, truth)]
        errors.append(est.phase_margin_deg - truth[1])
        cubic += est.g_order == 3
    return hits / len(errors), np.array(errors), cubic / len(errors)


def test_where_the_local_model_is_exact_the_intervals_hold_the_truth_95_percent_of_the_time():
    """Issue 32 item 4 on the interval's own assumptions: G_H exactly quadratic over the
    window and a fresh remnant in each record. The reported 95 % intervals of crossover,
    margin and lead hold the truth in 93-97.5 % of 600 records, so neither the residual's
    divisor nor the model-order allowance, which counts only a difference that passes
    Hausman's test (MODEL_TEST_CRITICAL), leaves them too narrow or too wide. The cubic,
    which is right too but noisier, is reported in at most 10 % of them: its test is
    one at 5 %. (The over-coverage on real trials came from that allowance, where the
    richer model differs by far more than its own noise: test_identification_quality.py.)"""
    coverage, errors, cubic = _coverage_over_records(np.random.default_rng(11), 600)
    assert errors.size >= 570, errors.size
    assert np.all((coverage >= 0.93) & (coverage <= 0.975)), coverage
    assert cubic <= 0.10, cubic


def test_a_g_h_the_quadratic_misses_is_read_from_the_cubic():
    """Issue 32 item 3: G_H with a cubic term and a remnant of 0.2 % of it, where the
    quadratic's misfit is most of its residual (its margin errors have an rms of about
    0.2 deg here). The cubic's difference passes the test in at least 85 % of 200
    records and is reported (``g_order`` 3): the margin's rms error is under 0.1 deg, and
    the intervals hold the truth in 90-99 % of the records."""
    coverage, errors, cubic = _coverage_over_records(np.random.default_rng(12), 200,
                                                     cubic=1.5, remnant=0.002)
    assert cubic >= 0.85, cubic
    assert np.sqrt(np.mean(errors ** 2)) < 0.1, errors
    assert np.all((coverage >= 0.90) & (coverage <= 0.99)), coverage


def test_a_crossing_that_keeps_moving_is_measured_on_the_window_it_was_fitted_on(monkeypatch):
    """The window is re-centred on the crossing up to four times. When the fourth fit's
    crossing still lies off its centre, the Jacobian, the richer model and the band-edge
    check must use the centre that fit was made on, not the next one proposed (they did,
    and on this weak-sea trial, seed 7 of E25-10 with a 1 deg remnant, the proposed
    window reached below 0 rad/s and numpy warned of a division by zero)."""
    import warnings

    from synthetic_operators import simulate_many

    import shiphandling.analysis.helmsman.local_loop as ll
    fitted, measured_on = [], []
    fit, jacobian = ll._iv_fit, ll._jacobian

    def spy_fit(I, E, D, kc, R, **kw):
        out = fit(I, E, D, kc, R, **kw)
        if not kw:
            fitted.append(out[0])
        return out

    def spy_jacobian(g, kc, *args):
        measured_on.append(kc)
        return jacobian(g, kc, *args)
    monkeypatch.setattr(ll, "_iv_fit", spy_fit)
    monkeypatch.setattr(ll, "_jacobian", spy_jacobian)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        simulate_many("mcruer", "E25-10", 600.0, range(7, 8), 1.0, "standard")
    assert len(fitted) == 4, ("this trial no longer takes four fits; choose another seed",
                              fitted)
    assert measured_on and set(measured_on) == {fitted[-1]}, (fitted, measured_on)
