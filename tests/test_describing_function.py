"""Identification of a known virtual helmsman in closed loop with an unstable ship (2.6)."""
import control
import numpy as np
import pytest
from analysis_helpers import analysed, errors, synthetic_trial

from shiphandling.analysis.helmsman.describing_function import (
    IdentificationError,
    estimate_describing_function,
    multisine_describing_function,
)
from shiphandling.analysis.helmsman.loop import crossover, loop_measures
from shiphandling.analysis.ship_response import plant_tf
from shiphandling.sim.disturbance import MultisineDesign
from shiphandling.sim.frequency import plant_phase, plant_response


def test_fourier_method_on_a_multisine_trial_is_within_1db_10deg(tmp_path):
    log, op, spec = synthetic_trial(tmp_path, disturbance="multisine")
    design = MultisineDesign.from_dict(log.meta["multisine"])
    df = multisine_describing_function(*analysed(log), 0.05, design.lines, design.period_s)
    g, p, m = errors(df, op.describing_function)
    assert m.sum() >= 10
    assert np.max(np.abs(g)) < 1.0 and np.max(np.abs(p)) < 10.0
    assert df.vaf > 0.99 and df.remnant_share < 0.01


def test_spectral_method_on_random_disturbance(tmp_path):
    """Without remnant: 20-minute trials within 1 dB / 10 deg over 0.05-0.5 rad/s; 10-minute
    trials within 1.2 dB / 10 deg (measured worst over 20 seeds: 1.08 dB at 0.12 rad/s,
    leakage next to the heavy sea's encounter-frequency peak; mean of the worst 0.74 dB)."""
    for duration, gain_tol in ((1200.0, 1.0), (600.0, 1.2)):
        for seed in range(3):
            log, op, _ = synthetic_trial(tmp_path, seed=seed, duration=duration)
            df, _ = estimate_describing_function(*analysed(log), 0.05, band=(0.05, 0.5))
            g, p, m = errors(df, op.describing_function)
            assert m.sum() >= 10
            assert np.max(np.abs(g)) < gain_tol, (duration, seed, g)
            assert np.max(np.abs(p)) < 10.0, (duration, seed, p)
            assert df.coherence_mean() > 0.9


def test_remnant_lowers_coherence_and_shows_in_remnant_share(tmp_path):
    shares, cohs = [], []
    for rem in (0.0, 1.0, 2.0):
        log, op, _ = synthetic_trial(tmp_path, sea="heavy", seed=3, remnant_deg=rem)
        df, _ = estimate_describing_function(*analysed(log), 0.05, band=(0.05, 0.5))
        shares.append(df.remnant_share)
        cohs.append(df.coherence_mean())
    assert cohs[0] > cohs[1] > cohs[2]
    assert shares[0] < shares[1] < shares[2]
    assert shares[0] < 0.1


def test_remnant_share_matches_injected_remnant_power(tmp_path):
    """The incoherent share of delta* power grows by the closed-loop remnant power
    S_nn/|1 + L|^2 over the band, computed from the injected remnant's spectrum. The
    same seed without remnant gives the estimator's own incoherence (smoothing of G
    across a segment's resolution, about 0.015 on 10-minute trials), subtracted."""
    shares = []
    for rem in (0.0, 1.5):
        log, op, spec = synthetic_trial(tmp_path, sea="heavy", seed=4, remnant_deg=rem)
        df, cs = estimate_describing_function(*analysed(log), 0.05, band=(0.05, 0.5))
        shares.append(df.remnant_share)
    m = df.in_band()
    w = df.omega[m]
    L = op.describing_function(w) * plant_response(spec.ship, w)
    a = np.exp(-op.remnant_omega * 0.05)
    rms = op.params()["remnant_rms"]
    S_nn = rms**2 * (1 - a**2) * 0.05 / np.pi / np.abs(1 - a * np.exp(-1j * w * 0.05)) ** 2
    S_dd = cs("d", "d")[np.searchsorted(cs.omega, w)]
    expected = np.sum(S_nn / np.abs(1 + L) ** 2) / np.sum(S_dd)
    assert shares[0] < 0.5 * shares[1]
    assert shares[1] - shares[0] == pytest.approx(expected, rel=0.35)


@pytest.mark.slow
def test_confidence_band_covers_truth_90_percent_over_50_seeds(tmp_path):
    """95% bands, default estimate (Welch, 75% overlap), 1 deg remnant, heavy sea on the
    bow. Measured minimum per frequency 0.92 (0.94 prewhitened); with 50% overlap it
    was 0.88 at 0.15 rad/s."""
    covered = []
    for seed in range(50):
        log, op, _ = synthetic_trial(tmp_path, sea="heavy-120", seed=seed, remnant_deg=1.0)
        df, _ = estimate_describing_function(*analysed(log), 0.05, band=(0.05, 0.5))
        m = df.in_band()
        covered.append(df.covers(op.describing_function(df.omega))[m])
    rate = np.mean(covered, axis=0)
    assert rate.min() >= 0.9, rate


def test_replayed_log_gives_identical_results(tmp_path):
    from shiphandling.analysis.helmsman.trial import analyze_trial
    from shiphandling.experiments import kinds
    from shiphandling.experiments.replay import replay_log
    from shiphandling.experiments.trial_log import read_trial

    log, _, spec = synthetic_trial(tmp_path / "a", remnant_deg=0.5)
    replay_log(log.folder, out_dir=tmp_path / "b")
    again = read_trial(next((tmp_path / "b").rglob("trial.json")).parent)
    a1 = analyze_trial(log.frame, spec, log.meta).to_dict()
    a2 = analyze_trial(again.frame, kinds.spec_from_meta(again.meta), again.meta).to_dict()
    for k in ("rms_heading_deg", "crossover_rad_s", "phase_margin_deg", "gain_db", "phase_deg"):
        assert a1[k] == a2[k]


def test_crossover_and_margin_agree_with_python_control(tmp_path):
    """A pure model loop (true G_H x ship) handed to our crossover and to stability_margins."""
    log, op, spec = synthetic_trial(tmp_path)
    ship = spec.ship
    w = np.logspace(-2, 0.5, 3000)
    L = op.describing_function(w) * plant_response(ship, w)
    wc, ph = crossover(w, np.abs(L), np.unwrap(np.angle(op.describing_function(w))) +
                       plant_phase(ship, w))
    Kp, TL, TI, TN = op.Kp, op.TL, op.TI, op.TN
    delay = control.tf(*control.pade(op._delay.n * 0.05, 6))
    Gh = control.tf([Kp * TL, Kp], np.polymul([TI, 1], [TN, 1])) * delay
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(Gh * plant_tf(ship))
    assert wc == pytest.approx(wgc, rel=1e-3)
    assert np.degrees(ph) + 180 == pytest.approx(pm, abs=0.2)
    gm2, pm2, sm2, wpc2, wgc2, wms2 = control.stability_margins(
        (np.abs(L), np.degrees(np.unwrap(np.angle(L))), w))
    assert wgc2 == pytest.approx(wc, rel=1e-3) and pm2 == pytest.approx(pm, abs=0.2)


def test_measured_loop_crosses_over_near_the_least_lead_frequency(tmp_path):
    log, op, spec = synthetic_trial(tmp_path, seed=1)
    df, _ = estimate_describing_function(*analysed(log), 0.05)
    lm = loop_measures(df, spec.ship)
    assert lm.crossover_rad_s == pytest.approx(lm.omega_theta_c, rel=0.2)
    assert lm.crossover_at_min_lead
    assert 20 < lm.phase_margin_deg < 40          # tuned for 30 deg
    assert lm.helmsman_lead_deg > -lm.theta_c_deg  # the helmsman supplies the lead


@pytest.mark.parametrize("case,needle", [("calm", "calm sea"), ("zero_helm", "constant"),
                                         ("nan", "NaN"), ("short", "segment length")])
def test_bad_inputs_say_what_cannot_be_estimated(case, needle):
    rng = np.random.default_rng(0)
    i, e, d = rng.normal(size=(3, 12000))
    if case == "calm":
        i = np.zeros(12000)
    elif case == "zero_helm":
        d = np.zeros(12000)
    elif case == "nan":
        e[500] = np.nan
    if case == "short":
        with pytest.raises(IdentificationError, match=needle):
            estimate_describing_function(i[:300], e[:300], d[:300], 0.05, nperseg=4096)
        return
    with pytest.raises(IdentificationError, match=needle):
        estimate_describing_function(i, e, d, 0.05)


def test_a_vanishing_residual_is_not_called_nonlinear():
    """Issue 32: ``nonlinear`` fired on noiseless 20-minute linear trials, a share of
    0.08 of a linear misfit of 3e-8. A command that is linear in the error up to a
    quadratic part of 1e-9 of its variance has a large RESET share (the quadratic
    terms explain all of that residual) but is linear for every purpose; with 1 % of
    the variance it is flagged."""
    from scipy.signal import lfilter

    from shiphandling.analysis.helmsman.linearity import MISFIT_FLOOR, linearity_test

    rng = np.random.default_rng(5)
    e = lfilter([1.0], [1.0, -0.98], rng.standard_normal(6000)) * 1e-3
    lin = lfilter([2.0, -1.5], [1.0], e)
    for size, flagged in ((3e-5, False), (3e-2, True)):
        d = lin + size * np.std(lin) * ((e / np.std(e)) ** 2 - 1)
        t = linearity_test(e, d, 0.2)       # 5 Hz: no decimation
        assert t.nonlinear_share > 0.5, t
        assert (t.linear_misfit > MISFIT_FLOOR) is flagged and t.nonlinear is flagged, t
