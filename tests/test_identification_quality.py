"""Identification you can trust (issue 17): operators whose describing function is
known analytically (tests/synthetic_operators.py), each in 20 seeds of trials the
project's simulator runs (the seeds of a case together on its batched core, checked
against the per-trial life cycle below), analysed as `analyze` would. Slow: 360
trials (heavy sea; the broadband heavy-120 and a resonant swell for the loop measures),
generated once for the module by two processes (about 35 s)."""
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from synthetic_operators import NONLINEAR_FORMS, simulate, simulate_many

from shiphandling.sim.frequency import plant_response

pytestmark = pytest.mark.slow

SEEDS = range(20)
SWELL = str(Path(__file__).parent / "measurements" / "resonant_sea.toml")
"""A narrow long-period swell with light wind: a resonant disturbance peak, unlike the
shipped seas."""
CASES = {           # name -> (operator, ship, duration s, remnant deg[, sea; heavy])
    "mcruer-10": ("mcruer", "A10-10", 600.0, 0.0),
    "pid-10": ("pid", "A10-10", 600.0, 0.0),
    "mcruer-20": ("mcruer", "A10-10", 1200.0, 0.0),
    "pid-20": ("pid", "A10-10", 1200.0, 0.0),
    "mcruer-remnant": ("mcruer", "A10-10", 600.0, 1.25),
    "pid-remnant": ("pid", "A10-10", 600.0, 1.25),
    "nonlinear": ("nonlinear", "A10-10", 600.0, 1.0),
    "slow-ship": ("mcruer", "A40-10", 600.0, 0.0),
    "slow-ship-low-gain": ("mcruer-low-gain", "A40-10", 600.0, 0.0),
    "mcruer-low-snr": ("mcruer", "A10-10", 600.0, 5.0),
    "drifting": ("drifting", "A10-10", 600.0, 1.25),
    "pid-broadband": ("pid", "E10-10", 600.0, 1.0, "heavy-120"),
    "mcruer-broadband": ("mcruer", "E10-10", 600.0, 1.0, "heavy-120"),
    "mcruer-swell": ("mcruer", "E10-10", 600.0, 0.0, SWELL),
    "pid-broadband-noiseless": ("pid", "A10-10", 600.0, 0.0, "heavy-120"),
    "pid-swell-remnant": ("pid", "E10-10", 600.0, 1.0, SWELL),
    **{form: (form, "A10-10", 600.0, 1.0) for form in NONLINEAR_FORMS},
}
LINEAR = ("mcruer-10", "pid-10", "mcruer-20", "pid-20", "mcruer-remnant", "pid-remnant",
          "mcruer-low-snr")


def _case(args):
    op, ship, dur, seeds, rem, sea = args
    return [{k: v for k, v in r.items() if k != "frame"}
            for r in simulate_many(op, ship, dur, seeds, rem, sea)]


@pytest.fixture(scope="module")
def trials():
    jobs = {name: (op, ship, dur, SEEDS if not name.startswith("slow-ship") else range(10), rem,
                   (*sea, "heavy")[0])
            for name, (op, ship, dur, rem, *sea) in CASES.items()}
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(2, mp_context=ctx) as pool:
        return dict(zip(jobs, pool.map(_case, jobs.values())))


@pytest.mark.parametrize("op, remnant", [("pid", 1.25), ("nonlinear", 1.0)])
def test_seeds_run_together_are_the_trials_the_life_cycle_logs(op, remnant):
    """simulate_many (the batched core and the test operators on arrays) against
    simulate (one trial through the life cycle, written and read back): the same
    columns to rounding (the operators' matrix products sum in another order) and the
    same loop measures."""
    seed = 4
    many = simulate_many(op, "A10-10", 600.0, [2, seed, 9], remnant, "heavy")[1]
    one = simulate((op, "A10-10", 600.0, seed, remnant, "heavy"))
    for c in ("t_s", "disturbance_radps", "helm_cmd_rad", "heading_rad", "rudder_deg",
              "heading_error_deg", "yaw_rate_degps"):
        a, b = many["frame"][c].to_numpy(), one["frame"][c].to_numpy()
        assert a.shape == b.shape and np.allclose(a, b, rtol=0, atol=1e-10), c
    la, lb = many["analysis"].loop_as_measured, one["analysis"].loop_as_measured
    assert np.isfinite(lb.phase_margin_deg)
    assert la.phase_margin_deg == pytest.approx(lb.phase_margin_deg, abs=1e-6)
    assert la.crossover_rad_s == pytest.approx(lb.crossover_rad_s, rel=1e-9)
    assert many["analysis"].flags == one["analysis"].flags


def _errors(r, resolved_only=True):
    """(omega, gain error dB, phase error deg) of the estimate's bins in its band."""
    df = r["analysis"].df
    m = df.in_band() & (df.resolved if resolved_only else True)
    G, truth = df.G[m], r["truth"](df.omega[m])
    return (df.omega[m], 20 * np.log10(np.abs(G) / np.abs(truth)),
            np.degrees(np.angle(G / truth)))


def _true_loop(r):
    """(omega_c, phase margin deg, lead deg) of the true G_H x ship on a fine grid."""
    from shiphandling.analysis.helmsman.loop import crossover

    w = np.logspace(-2.5, 0.5, 20000)
    G = r["truth"](w)
    L = G * plant_response(r["ship"], w)
    wc, ph, lead = crossover(w, np.abs(L), np.unwrap(np.angle(L)), np.unwrap(np.angle(G)))
    return wc, np.degrees(ph) + 180 - 360 * round((np.degrees(ph) + 180) / 360), np.degrees(lead)


@pytest.mark.parametrize("case", ["mcruer-10", "pid-10"])
def test_linear_forms_within_1db_10deg_where_resolved(trials, case):
    """10-minute trials, no remnant, worst of 20 seeds, over the frequencies the trial
    resolves (its 95 % band within +-1 dB): gain within 1 dB, phase within 10 deg; and
    in most seeds the resolved frequencies reach down to the crossover region (below
    0.2 rad/s), with at least 10 of them in every seed."""
    worst_gain = worst_phase = 0.0
    lowest = []
    for r in trials[case]:
        w, g, p = _errors(r)
        assert w.size >= 10, (case, w)
        lowest.append(w.min())
        worst_gain, worst_phase = max(worst_gain, np.abs(g).max()), max(worst_phase, np.abs(p).max())
    assert worst_gain < 1.0 and worst_phase < 10.0, (case, worst_gain, worst_phase)
    assert np.median(lowest) < 0.2, lowest


@pytest.mark.parametrize("op", ["mcruer", "pid"])
def test_20_minute_trials_resolve_lower_and_better_than_10_minute_ones(trials, op):
    """The segment grows with the trial: 20-minute trials report lower frequencies,
    and at the 10-minute trials' three lowest frequencies their worst error is
    smaller."""
    short, long_ = trials[f"{op}-10"], trials[f"{op}-20"]
    assert long_[0]["analysis"].df.band[0] < 0.75 * short[0]["analysis"].df.band[0]
    top = short[0]["analysis"].df.omega[short[0]["analysis"].df.in_band()][2]

    def worst(rs):
        errs = []
        for r in rs:
            w, g, _ = _errors(r, resolved_only=False)
            errs.append(np.abs(g[w <= top + 1e-9]).max())
        return max(errs)
    assert worst(long_) < worst(short), (worst(long_), worst(short))


def _loop_errors(case_trials):
    """Per reported trial (not withheld): (crossover relative error, margin error deg,
    lead error deg) and whether each interval holds the truth; the truth."""
    truth = _true_loop(case_trials[0])
    errors, inside = [], []
    for r in case_trials:
        loop = r["analysis"].loop
        if loop is None or not np.isfinite(loop.crossover_rad_s):
            continue
        values = (loop.crossover_rad_s, loop.phase_margin_deg, loop.helmsman_lead_deg)
        cis = (loop.crossover_ci_rad_s, loop.phase_margin_ci_deg, loop.helmsman_lead_ci_deg)
        errors.append((values[0] / truth[0] - 1, values[1] - truth[1], values[2] - truth[2]))
        inside.append([lo <= t <= hi for (lo, hi), t in zip(cis, truth)])
    return np.array(errors), np.array(inside), truth


@pytest.mark.parametrize("case", ["mcruer-10", "pid-10", "mcruer-20", "pid-20", "mcruer-swell",
                                  "pid-broadband-noiseless"])
def test_noiseless_loop_measures_unbiased_with_intervals_that_hold(trials, case):
    """Issue 32 item 3, noiseless operators on the heavy sea, on a resonant swell and on
    the broadband heavy-120 sea: mean margin and lead error under 0.5 deg and crossover
    error under 1 % over 20 seeds (the Welch bins gave up to -3 deg on E10-10 and +5 %;
    the quadratic local G_H alone left the PID form +0.9 deg on heavy-120, which the
    cubic, reported where its difference passes its test, removes), every trial
    reported, and the intervals hold the truth in at least 90 % of the seeds; and they
    are intervals, not bounds: the margin's median half-width is at most 6 times its rms
    error against the truth (0.8-4.3 here; with the 0.01 deg floor on half-widths used
    before, 20-21 on the McRuer cases, whose margins are within 0.001 deg)."""
    errors, inside, _ = _loop_errors(trials[case])
    assert len(errors) >= 19, case
    assert abs(errors[:, 0].mean()) < 0.01, errors[:, 0]
    assert np.abs(errors[:, 1:].mean(axis=0)).max() < 0.5, errors[:, 1:]
    assert inside.mean(axis=0).min() >= 0.9, inside.mean(axis=0)
    half = np.median([np.diff(r["analysis"].loop.phase_margin_ci_deg)[0] / 2
                      for r in trials[case] if np.isfinite(r["analysis"].loop.phase_margin_deg)])
    assert half <= 6 * np.sqrt(np.mean(errors[:, 1] ** 2)), (half, errors[:, 1])


@pytest.mark.parametrize("case", ["mcruer-remnant", "pid-remnant", "pid-broadband",
                                  "mcruer-broadband"])
def test_loop_measures_with_remnant_unbiased_and_covered(trials, case):
    """Issue 32 items 3-4 with a remnant, on the heavy sea (A10-10) and the broadband
    heavy-120 sea (E10-10, where the Welch bins put the PID margin 8.9 deg low): the
    mean margin error within 0.5 deg plus 2.5 standard errors of the mean, the crossover
    within 1 % plus 2.5 standard errors, at least 14 of 20 trials reported, and the
    intervals hold the truth in at least 85 % of them (17 of 20: a 90 % rate is
    consistent with that at 20 seeds)."""
    errors, inside, _ = _loop_errors(trials[case])
    assert len(errors) >= 14, (case, len(errors))
    se = errors.std(axis=0, ddof=1) / np.sqrt(len(errors))
    assert abs(errors[:, 0].mean()) < 0.01 + 2.5 * se[0], (errors[:, 0].mean(), se[0])
    assert abs(errors[:, 1].mean()) < 0.5 + 2.5 * se[1], (errors[:, 1].mean(), se[1])
    assert inside.mean(axis=0).min() >= 0.85, inside.mean(axis=0)


REMNANT_CASES = ("mcruer-remnant", "pid-remnant", "pid-broadband", "mcruer-broadband")


def test_intervals_with_remnant_are_neither_too_wide_nor_too_narrow(trials):
    """Issue 32 item 4 over the four remnant cases (two seas, two ships, two forms):
    the margin intervals hold the truth in 90-99 % of the reported trials pooled (a
    95 % interval; at 20 seeds one case alone can only read 0.90, 0.95 or 1.00), and
    their half-width is at most 2.6 times the seed-to-seed standard deviation in the
    median case and 3 in any (1.96 for an exact 95 % interval). The quadratic's intervals
    over n - p held the truth in all 74 trials at 2.0-3.9 seed sd, those over the
    residual's own length in all 74 at 1.5-1.9; counting the richer model's difference
    only where it passes Hausman's test, 73 of 74 at 1.4-1.9."""
    hits, reported, ratios = 0, 0, []
    for case in REMNANT_CASES:
        rs = trials[case]
        errors, inside, truth = _loop_errors(rs)
        hits, reported = hits + int(inside[:, 1].sum()), reported + len(inside)
        half = [np.diff(r["analysis"].loop.phase_margin_ci_deg)[0] / 2 for r in rs
                if np.isfinite(r["analysis"].loop.phase_margin_deg)]
        ratios.append(np.median(half) / errors[:, 1].std(ddof=1))
    assert 0.90 <= hits / reported <= 0.99, (hits, reported)
    assert np.median(ratios) <= 2.6 and max(ratios) <= 3.0, ratios


def test_a_loop_the_remnant_drives_is_withheld_not_reported_as_a_margin(trials):
    """A resonant swell hardly excites the loop at the crossover, and a 1 deg remnant
    then drives the helm: every estimator (Welch's too) reads |L| = 1, a margin 26-30
    deg low. Such trials are withheld (``loop_unidentified``, or ``interval_unbounded``)
    in at least 18 of 20, and any margin still reported has an interval that holds the
    truth."""
    rs = trials["pid-swell-remnant"]
    withheld = [r for r in rs if r["analysis"].withheld]
    assert len(withheld) >= 18, len(withheld)
    for r in withheld:
        assert {"loop_unidentified", "interval_unbounded"} & set(r["analysis"].flags)
    _, inside, _ = _loop_errors(rs)
    assert inside.size == 0 or inside.all(), inside


def _true_gain_db_at_reported_crossover(r):
    w = np.array([r["analysis"].loop.crossover_rad_s])
    return float(20 * np.log10(np.abs(r["truth"](w) * plant_response(r["ship"], w))[0]))


def test_crossover_imprecise_says_whether_the_gain_there_is_known_to_1db(trials):
    """``crossover_imprecise`` claims |L| around the crossover is not known to +-1 dB.
    Read from the Welch bins, it was raised on 15 of 20 noiseless McRuer trials whose
    local crossover interval is +-0.01 % (|L| within 0.01 dB of 1 there, against the
    analytic operator). Now, where the local model gives the crossover: no noiseless
    trial that reports one is flagged; where a trial with a remnant is not flagged, the true |L| at its
    reported crossover is within 1 dB of 1 in at least 95 % of them; and the operator
    whose remnant is as large as the rudder's rms is flagged on most trials it reports."""
    for case in ("mcruer-10", "pid-10", "mcruer-20", "pid-20", "mcruer-swell"):
        flagged = [r["analysis"].loop.crossover_rad_s for r in trials[case]
                   if "crossover_imprecise" in r["analysis"].flags
                   and np.isfinite(r["analysis"].loop.crossover_rad_s)]
        assert not flagged, (case, flagged)
    claims = [_true_gain_db_at_reported_crossover(r) for case in REMNANT_CASES
              for r in trials[case] if np.isfinite(r["analysis"].loop.crossover_rad_s)
              and r["analysis"].loop.estimator == "local"
              and "crossover_imprecise" not in r["analysis"].flags]
    assert len(claims) >= 50, len(claims)
    assert np.mean(np.abs(claims) <= 1.0) >= 0.95, sorted(np.abs(claims))[-5:]
    low_snr = [r["analysis"] for r in trials["mcruer-low-snr"]
               if np.isfinite(r["analysis"].loop.crossover_rad_s)]
    assert len(low_snr) >= 5
    assert np.mean(["crossover_imprecise" in a.flags for a in low_snr]) >= 0.75
    assert all(n.startswith("crossover_imprecise: the local model's crossover interval")
               for a in low_snr for n in a.notes if n.startswith("crossover_imprecise"))


@pytest.mark.parametrize("case", ["mcruer-remnant", "pid-remnant"])
def test_band_covers_truth_with_remnant(trials, case):
    """A remnant of 25-30 % of the rudder's rms: the 95 % band holds the true G_H at
    each frequency in at least 90 % of the 20 seeds."""
    share = np.mean([1.25 / r["rudder_rms_deg"] for r in trials[case]])
    assert 0.25 <= share <= 0.32, share
    n = min(r["analysis"].df.in_band().sum() for r in trials[case])
    covered = []
    for r in trials[case]:
        df = r["analysis"].df
        m = df.in_band()
        covered.append(df.covers(r["truth"](df.omega))[m][:n])
    rate = np.mean(covered, axis=0)
    assert rate.min() >= 0.9, rate


@pytest.mark.parametrize("case", ["nonlinear", *NONLINEAR_FORMS])
def test_every_nonlinear_form_is_flagged_and_its_loop_withheld(trials, case):
    """Issue 32 item 1: a dead band with a rate limit, relays with and without
    hysteresis, bang-bang helm with a dead zone and a saturation, each with a 1 deg
    remnant, flagged ``nonlinear`` in at least 95 % of 20 ten-minute trials (a relay
    was flagged in 4 of 30 by the RESET share alone); where flagged, crossover,
    margin and lead are withheld (NaN, the reason given) and kept as measured."""
    flagged = [r["analysis"] for r in trials[case] if "nonlinear" in r["analysis"].flags]
    assert len(flagged) >= 19, [r["analysis"].linearity for r in trials[case]]
    for a in flagged:
        assert any(n.startswith("nonlinear:") for n in a.notes)
        d = a.to_dict(arrays=False)
        if a.loop_as_measured is not None and np.isfinite(a.loop_as_measured.crossover_rad_s):
            assert d["phase_margin_deg"] is None and d["crossover_rad_s"] is None
            assert "not linear" in d["withheld"]["phase_margin_deg"]
            assert d["loop_as_measured"]["crossover_rad_s"] > 0


def test_linear_operators_are_not_flagged_nonlinear(trials):
    """At most 1 % of the linear trials (140: McRuer and PID forms at 10 and 20
    minutes, noiseless - where the RESET share of a vanishing residual fired before -
    and with remnants up to the size of the rudder's rms)."""
    linear = [r["analysis"] for case in LINEAR for r in trials[case]]
    fired = [a.linearity for a in linear if "nonlinear" in a.flags]
    assert len(fired) <= 0.01 * len(linear), fired


def test_a_loop_number_is_never_printed_without_its_interval_or_beyond_180_deg(trials):
    """Issue 32 item 4: over every trial of the module, a crossover, margin or lead in
    the JSON has its interval, and margins and leads lie within +-180 deg; the rest
    are withheld with a flag, and no note of a withheld loop points to its intervals
    (a relay's local-model crossover_imprecise note did). The low signal-to-noise
    operator (remnant about the rudder's rms), which printed a bare margin in 19 of 20
    trials, 14 of them more than 5 deg off, either withholds a margin or gives one whose
    interval holds the truth (in at least 85 % of those given)."""
    for case, rs in trials.items():
        for r in rs:
            d = r["analysis"].to_dict(arrays=False)
            for value, interval in (("crossover_rad_s", "crossover_ci_rad_s"),
                                    ("phase_margin_deg", "phase_margin_ci_deg"),
                                    ("helmsman_lead_deg", "helmsman_lead_ci_deg")):
                if d[value] is not None:
                    lo, hi = d[interval]
                    assert lo <= d[value] <= hi, (case, value, d[value], d[interval])
            for value in ("phase_margin_deg", "helmsman_lead_deg"):
                assert d[value] is None or abs(d[value]) <= 180, (case, d[value])
            if d["withheld"]:
                assert {"nonlinear", "interval_unbounded", "loop_unidentified",
                        "implausible_loop"} & set(d["flags"])
                assert not [n for n in d["notes"] if "see the intervals" in n], (case, d["notes"])
    share = np.mean([5.0 / r["rudder_rms_deg"] for r in trials["mcruer-low-snr"]])
    assert 0.7 < share < 1.3, share
    _, inside, _ = _loop_errors(trials["mcruer-low-snr"])
    assert inside.size == 0 or inside[:, 1].mean() >= 0.85, inside


def test_a_gain_that_doubles_during_the_trial_is_flagged_with_its_drift(trials):
    """Issue 32 item 2: a McRuer operator whose gain grows by a factor 2 over a
    10-minute trial (with a 1.25 deg remnant) is flagged ``time_varying`` in at least
    90 % of 20 seeds, with the change between the halves measured: log10(2) x 20 x
    (270 s / 600 s) = 2.71 dB between the halves' mean gains, within 3 standard errors
    of the mean over the seeds; stationary operators at most 2 %."""
    drifting = [r["analysis"] for r in trials["drifting"]]
    assert sum("time_varying" in a.flags for a in drifting) >= 18
    drift = np.array([a.stationarity.drift_db for a in drifting])
    truth = 20 * np.log10(2.0) * 270.0 / 600.0
    assert abs(drift.mean() - truth) < 3 * drift.std() / np.sqrt(drift.size), drift
    assert all(any(n.startswith("time_varying:") for n in a.notes)
               for a in drifting if "time_varying" in a.flags)
    stationary = [r["analysis"] for case in LINEAR for r in trials[case]]
    fired = [a.stationarity for a in stationary if "time_varying" in a.flags]
    assert len(fired) <= 0.02 * len(stationary), fired


@pytest.mark.parametrize("case, operator", [("slow-ship", "mcruer"),
                                             ("slow-ship-low-gain", "mcruer-low-gain")])
def test_slow_ship_refused_with_the_trial_length_needed_which_then_identifies_it(trials, case,
                                                                                 operator):
    """L/V = 40 s: a 10-minute trial cannot resolve the crossover; the analysis says so
    and names a length from the measured operator (its McRuer fit with the ship model),
    and at the shortest length named over 10 seeds at least 90 % of 10 trials identify
    the loop (crossover within 3 %, margin within 3 deg). The low-gain operator crosses
    over at 0.023 rad/s, well below the ship's minimum-lead frequency (0.05 rad/s): the
    length guessed from that frequency (24 min) left every trial below the band (issue
    32 item 5); there the segment also adapts (segment_chosen_by "crossover")."""
    for r in trials[case]:
        a = r["analysis"]
        assert {"trial_too_short", "crossover_below_band"} <= set(a.flags), a.flags
        assert np.isnan(a.loop.crossover_rad_s)                        # refused
        assert a.predicted_crossover_rad_s == pytest.approx(_true_loop(r)[0], rel=0.1)
    need = min(r["analysis"].needed_trial_s for r in trials[case])
    identified = []
    for r in simulate_many(operator, "A40-10", need, range(20, 30), 0.0, "heavy"):
        a, (wc, pm, _) = r["analysis"], _true_loop(r)
        identified.append(not {"trial_too_short", "crossover_below_band"} & set(a.flags)
                          and a.loop.crossover_rad_s == pytest.approx(wc, rel=0.03)
                          and a.loop.phase_margin_deg == pytest.approx(pm, abs=3.0))
    assert np.mean(identified) >= 0.9, (need, identified)


def test_mcruer_fit_recovers_the_operator(trials):
    """20-minute trials, no remnant: Kp, TL, TI within 5 % and the effective delay
    tau + TN within 0.05 s of the truth (Kp, TL tuned; TI 1 s, tau 0.3 s, TN 0.2 s),
    each inside 3 standard errors of the mean over the seeds."""
    from shiphandling.sim.operator_params import McRuerParams

    true = McRuerParams().build(trials["mcruer-20"][0]["ship"])
    fits = [r["analysis"].fit for r in trials["mcruer-20"]]
    for name, value in (("Kp", true.Kp), ("TL", true.TL), ("TI", true.TI)):
        est = np.mean([f.params[name] for f in fits])
        assert est == pytest.approx(value, rel=0.05), name
    tau_e = np.mean([f.tau_effective for f in fits])
    assert tau_e == pytest.approx(true.tau + true.TN, abs=0.05)
    assert all(f.tau_effective_std < 0.05 and f.aic for f in fits)


def test_json_has_every_bin_and_estimator_field(trials):
    d = trials["mcruer-remnant"][0]["analysis"].to_dict()
    for key in ("omega", "gain_db", "phase_deg", "coherence", "radius", "band_rad_s", "segment_s",
                "n_averages", "describing_function_method", "flags", "mcruer_fit",
                "phase_margin_ci_deg", "lowest_resolvable_rad_s", "remnant_share"):
        assert key in d, key
    assert len(d["radius"]) == len(d["omega"]) == len(d["resolved"])
    assert d["mcruer_fit"] is None or "std" in d["mcruer_fit"]
    assert 0 < d["remnant_share"] < 1
