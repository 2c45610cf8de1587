"""The pieces of a participant model (issue 36 item 1), each against an independent
reference: the fitted operator's output against the per-step controller, the remnant
against the planted one, the lead rule's likelihood against planted numbers, the Wilson
interval against scipy."""
from dataclasses import replace

import numpy as np
import pytest
from planted_participants import people_of, planted_trials, sea_of, ships_of
from scipy.stats import binomtest

from shiphandling.analysis.helmsman.operator_fit import McRuerFit
from shiphandling.analysis.helmsman.participant_model import (fit_participant, lead_posterior,
                                                              without_ship)
from shiphandling.analysis.helmsman.remnant_model import fitted_operator_output
from shiphandling.experiments.prediction import wilson
from shiphandling.sim.controllers import McRuerHelmsman, Observation
from shiphandling.sim.units import DEG

SHIPS = ["A10-4", "E10-5", "A10-20"]


@pytest.fixture(scope="module")
def planted():
    people = people_of(2)
    return people, planted_trials(people, ships_of(SHIPS), sea_of("heavy"))


def test_the_fitted_operator_runs_as_the_per_step_controller_does():
    """remnant_model's filter of the fit (scipy lfilter of Tustin's rule) against the
    simulator's own McRuerHelmsman stepped sample by sample."""
    p = {"Kp": 2.3, "TL": 4.1, "TI": 0.6, "tau": 0.3, "TN": 0.12}
    fit = McRuerFit(p, {k: 0.0 for k in p}, p["TN"], 0.0, True)
    e = np.random.default_rng(3).standard_normal(3000) * 0.05
    helm = McRuerHelmsman(p["Kp"], p["TL"], p["TI"], p["tau"], p["TN"], dt=0.05)
    ref = np.array([helm.command(Observation(0.0, -x, 0.0, 0.0, 0.0)) for x in e])
    np.testing.assert_allclose(fitted_operator_output(fit, e, 0.05), ref, rtol=1e-9, atol=1e-12)


def test_the_remnant_of_each_trial_is_the_planted_one(planted):
    """The closed-loop residual's first-order fit recovers the planted remnant's rms
    within 10 % and its corner (2 rad/s) within 20 %, trial by trial."""
    people, ev = planted
    fitted = [(p, t) for p in people for t in ev[p.id] if t.remnant is not None]
    assert len(fitted) >= 5                   # a lost trial may have too few bins to fit
    for p, t in fitted:
        assert t.remnant.rms_rad == pytest.approx(p.traits.remnant_rms_rad, rel=0.10), t.key
        assert t.remnant.omega_radps == pytest.approx(p.traits.remnant_omega_radps, rel=0.2)


def test_the_lead_rule_is_recovered_from_planted_leads():
    """lead = min(need + m, L_max) with m = 20, L_max = 30 and 1-deg errors: the grid's
    medians land within 1.5 deg and their intervals hold the planted values."""
    need = np.array([5.0, 9.0, 14.0, 22.0, 30.0])
    lead = np.minimum(need + 20.0, 30.0) + np.array([0.4, -0.8, 0.3, -0.2, 0.6])
    post = lead_posterior(need, lead, np.ones(5))
    m_lo, m_mid, m_hi = post.quantiles("m")
    l_lo, l_mid, l_hi = post.quantiles("lmax")
    assert abs(m_mid - 20.0) < 1.5 and m_lo < 20.0 < m_hi
    assert abs(l_mid - 30.0) < 1.5 and l_lo < 30.0 < l_hi


def test_a_lead_limit_never_reached_stays_open_to_the_box():
    """Every trial unconstrained (lead = need + 25): the largest lead is bounded below by
    what was shown and its interval reaches far above it."""
    need = np.array([5.0, 10.0, 15.0])
    post = lead_posterior(need, need + 25.0, np.ones(3))
    lo, _, hi = post.quantiles("lmax")
    assert lo > 38.0 and hi > 55.0


def test_the_planted_adaptation_is_recovered(planted):
    people, ev = planted
    for p in people:
        m = fit_participant(ev[p.id], p.id)
        assert m.predictable, m.reason
        assert m.crossover_scale == pytest.approx(p.traits.crossover_scale, rel=0.05)
        assert m.remnant_rms_deg == pytest.approx(p.traits.remnant_rms_rad / DEG, rel=0.10)
        assert m.own_lag_s == pytest.approx(p.traits.tau_s + p.traits.TN_s, abs=0.2)


def test_a_participant_flagged_time_varying_or_nonlinear_is_not_predictable(planted):
    people, ev = planted
    trials = ev[people[0].id]
    for flag in ("time_varying", "nonlinear"):
        flagged = [replace(trials[0], flags=trials[0].flags + (flag,))] + trials[1:]
        m = fit_participant(flagged)
        assert not m.predictable and flag in m.reason and trials[0].key in m.reason
        with pytest.raises(ValueError, match="not predictable"):
            m.sample_traits(3, np.random.default_rng(0))


def test_one_ship_is_not_enough_for_a_model(planted):
    people, ev = planted
    one = without_ship(without_ship(ev[people[0].id], "A10-4"), "E10-5")
    m = fit_participant(one)
    assert not m.predictable and "fewer than two ships" in m.reason


@pytest.mark.parametrize("k,n", [(0, 40), (3, 40), (40, 40), (17, 23)])
def test_the_loss_probability_interval_is_wilson_s(k, n):
    ci = binomtest(k, n).proportion_ci(method="wilson")
    assert wilson(k, n) == pytest.approx((ci.low, ci.high), abs=1e-9)
