"""The McRuer fit's effective delay on the project's own virtual participants
(sim.human_operators: a pure lead, no lag TI), whose delay and neuromuscular lag are
planted: with only "TI and TN free" and "TN = 0" on offer, the fit put a lag TI where
the delay was and read tau + TN = 0.000 s (tau on its lower bound) in 8 of the default
study's 16 main trials (analysis/helmsman/operator_fit.py)."""
from __future__ import annotations

import numpy as np
import pytest
from planted_participants import people_of, sea_of, ships_of

from shiphandling.analysis.helmsman.operator_fit import MODELS
from shiphandling.analysis.helmsman.remnant_model import fitted_operator_output, remnant_estimate
from shiphandling.analysis.helmsman.report import write_trial_report
from shiphandling.analysis.helmsman.trial import analyze_trial
from shiphandling.experiments.limits.runner import Cell, cell_spec, run_cells
from shiphandling.experiments.limits.study import history_frame
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.units import DEG

DT = 0.05


@pytest.fixture(scope="module")
def fitted():
    """Eight planted participants on two ships in two seas, 10 minutes each: [(traits,
    TrialAnalysis)]."""
    people = people_of(8)
    cells = [Cell(ship, sea_of(sea), p.id, p.number, p.traits, 600.0, 60.0, DT, 11)
             for sea in ("heavy", "standard") for ship in ships_of(["E10-10", "A10-10"])
             for p in people]
    res = run_cells(cells, keep=tuple(range(len(cells))))
    return [(c.traits, analyze_trial(history_frame(res.histories[j], DT), cell_spec(c),
                                     {"status": "complete"}, key=f"{c.participant}/{c.ship.name}"))
            for j, c in enumerate(cells)]


def test_total_lag_of_planted_participants_is_recovered_within_its_error(fitted):
    """The planted operator has a delay and a neuromuscular lag and no lag TI, so the
    fit's total lag tau + TI + TN should read the planted tau + TN: within 0.08 s in the
    median trial, within 2 standard errors in 85 % of the trials and 4.5 in all, and at
    most one under 0.05 s against a planted 0.36-0.52 s (the old fit's tau + TN read 0.000
    in 15 of these 30 trials, tau on its lower bound). Where a pure lead is chosen, tau +
    TN is that same figure. Measured: median error -0.03 s, 27 of 30 within 2 standard
    errors, the largest 3.8."""
    z, err = [], []
    fits = [(traits, a) for traits, a in fitted if a.fit is not None]
    assert len(fits) >= 0.75 * len(fitted)       # the rest: under 6 frequencies to +-30 %
    for traits, a in fits:
        true = traits.tau_s + traits.TN_s
        f = a.fit
        assert np.isfinite(f.total_lag_std) and f.total_lag_std > 0, (a.key, f)
        assert f.total_lag == pytest.approx(f.params["tau"] + f.params["TI"] + f.TN)
        if f.model == "TI = 0, TN = 0":
            assert f.tau_effective == pytest.approx(f.total_lag, abs=1e-8)
        err.append(f.total_lag - true)
        z.append(err[-1] / f.total_lag_std)
    z = np.abs(z)
    assert abs(np.median(err)) <= 0.08, np.round(err, 3)
    assert np.mean(z <= 2.0) >= 0.85 and z.max() <= 4.5, np.round(z, 2)
    assert sum(a.fit.total_lag < 0.05 for _, a in fits) <= 1


def test_aic_chooses_a_pure_lead_for_a_pure_lead_operator(fitted):
    """The planted operator has no lag TI: the pure lead (TI = TN = 0) is chosen in at
    least 75 % of the trials (measured 25 of 30), and its lags are reported as left out
    (1e-9 s, standard error 0), not as fitted values."""
    fits = [a for _, a in fitted if a.fit is not None]
    chosen = [a.fit.model for a in fits]
    pure = [m for m in chosen if m == "TI = 0, TN = 0"]
    assert len(pure) >= 0.75 * len(chosen), chosen
    for a in fits:
        if "TI" in MODELS[a.fit.model]:
            assert a.fit.params["TI"] == MODELS[a.fit.model]["TI"] and a.fit.std["TI"] == 0
        assert set(a.fit.at_bound) <= set(a.fit.params)
        assert a.fit.to_dict()["aic"].keys() == MODELS.keys()


def test_trial_page_says_which_lags_the_model_leaves_out(fitted, tmp_path):
    """The page shows a left-out lag as "not in the model" (it printed 1e-09 +- 0) and a
    parameter on a bound of the search as such."""
    a = next(a for _, a in fitted if a.fit is not None and "TI" in MODELS[a.fit.model])
    html = write_trial_report(a, tmp_path).read_text(encoding="utf-8")
    fit_table = html[html.index("<h2>McRuer fit</h2>"):].split("</table>")[0]
    assert "<th class='l'>TI</th><td>0 (not in the model)</td>" in fit_table
    assert "1e-09" not in fit_table and a.fit.model in fit_table
    for name in a.fit.at_bound:
        assert f"<th class='l'>{name}</th>" in fit_table
    assert fit_table.count("on a bound of the search: no standard error") == len(a.fit.at_bound)
    assert "tau + TI + TN (total lag)" in fit_table


def test_a_delay_on_its_bound_is_withheld_and_the_total_lag_kept(fitted, tmp_path):
    """A one-lag fit can put the whole delay into TI, leaving tau on its lower bound: tau
    + TN read 0.000 +- 0.2 s there. It is withheld (NaN, and said so on the page); the
    total lag, which the band determines, is kept."""
    bound = [a for _, a in fitted if a.fit is not None and {"tau", "TN"} & set(a.fit.at_bound)]
    assert bound                                  # measured: 5 of the 30
    for a in bound:
        assert np.isnan(a.fit.tau_effective) and np.isnan(a.fit.tau_effective_std)
        assert np.isfinite(a.fit.total_lag) and a.fit.total_lag > 0.2
    html = write_trial_report(bound[0], tmp_path).read_text(encoding="utf-8")
    assert "withheld (the delay is on a bound of the search: see the total lag)" in html


def test_a_model_without_lags_simulates_as_the_helm_it_was_fitted_to(fitted):
    """Kp (1 + TL s) e^(-tau s) has no lag: Tustin's rule gave its simulation a pole at
    z = -1, and the remnant estimate of 5 held-out prediction trials failed on a residual
    of 370 rad rms. Simulated (McRuerFit.simulated) on the recorded heading error, its
    output stays the size of the helm command (the residual under 2 of the command's rms,
    measured 0.03-1.17) and the remnant fitted to it is smaller than the command."""

    lagless = [a for _, a in fitted if a.fit is not None and a.fit.model == "TI = 0, TN = 0"]
    assert len(lagless) >= 10
    for a in lagless:
        part = a.frame[a.frame["t_s"] >= a.spec.run_in_s - 1e-9]
        e, d = part["heading_error_deg"].to_numpy() * DEG, part["helm_cmd_rad"].to_numpy()
        residual = np.std(d - fitted_operator_output(a.fit, e, DT)) / np.std(d)
        r = remnant_estimate(a.fit, e, d, DT)
        assert residual < 2.0 and r.rms_rad < np.std(d), (a.key, residual, r)


def test_a_lag_of_the_delay_s_size_is_told_apart_or_the_delay_withheld():
    """A McRuer operator with a lag TI of 0.3 s beside tau 0.3 s and TN 0.2 s. Without a
    remnant (A10-10, `heavy`) the one-lag model holds TI and tau + TN reads within 0.06 s
    of 0.5 (measured over 12 seeds: 0.45-0.51, TI 0.28-0.35). With a 1 deg remnant
    (E10-10) the band cannot tell the lag from the delay: the total lag reads within 0.12
    s of 0.8 (measured 0.79-0.89), and tau + TN, where it is not withheld for a delay on
    its bound (8 of 12), says little, so only the total lag is held to the truth there.
    With two one-lag models on offer (TI free, or TN free) the choice between the two
    names was a tie, and 4 of the 12 noiseless trials read tau + TN 0.79 +- 0.005 s.
    8 seeds here."""
    from synthetic_operators import simulate_many

    from shiphandling.sim.operator_params import McRuerParams

    ship = load_ship("A10-10")
    true = McRuerParams(TI_s=0.3).build(ship)
    clean = [r["analysis"].fit for r in simulate_many("mcruer-small-lag", "A10-10", 600.0,
                                                      range(8), 0.0, "heavy")]
    assert all(f is not None and f.model != "TI = 0, TN = 0" for f in clean)
    for f in clean:
        assert f.tau_effective == pytest.approx(true.tau + true.TN, abs=0.06), f
        assert f.params["TI"] == pytest.approx(true.TI, abs=0.06)
    noisy = [r["analysis"].fit for r in simulate_many("mcruer-small-lag", "E10-10", 600.0,
                                                      range(8), 1.0, "heavy")]
    noisy = [f for f in noisy if f is not None]
    assert len(noisy) >= 7
    for f in noisy:
        assert f.total_lag == pytest.approx(true.tau + true.TI + true.TN, abs=0.12), f
        assert np.isnan(f.tau_effective) == bool({"tau", "TN"} & set(f.at_bound))
