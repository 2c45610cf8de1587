"""Study-level statistics (issue 17, items 7-8): per condition across participants,
within-participant comparisons, learning, the tidy CSVs and the study page; and a
shipped default study that asks the thesis's question."""
import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from shiphandling.analysis.helmsman.study_stats import (
    compare_conditions,
    condition_table,
    learning_table,
    participant_means,
)

STUDY = """[study]
name = "stats"
order_seed = 5
[defaults]
sea = "heavy"
duration_s = 400.0
run_in_s = 40.0
[virtual]
kind = "mcruer"
remnant_rms_deg = 0.5
[[block]]
name = "practice"
practice = true
  [[block.trial]]
  name = "warm-up"
  ship = "A10-4"
  duration_s = 60.0
  run_in_s = 10.0
[[block]]
name = "main"
order = "latin"
  [[block.trial]]
  name = "easy"
  ship = "A10-4"
  [[block.trial]]
  name = "hard"
  ship = "E10-10"
"""


def _frame(values):
    """Participant x condition rows with one measure (the others empty)."""
    rows = []
    for (person, ship, lead), v in values.items():
        rows.append({"participant": person, "ship": ship, "sea": "heavy", "instruments": "all",
                     "required_lead_deg": lead, "sequence": 1, "rms_heading_deg": v})
    frame = pd.DataFrame(rows)
    for m in ("rms_rudder_deg", "crossover_rad_s", "phase_margin_deg", "helmsman_lead_deg",
              "tlx_weighted", "handling_rating"):
        frame[m] = np.nan
    return frame


def test_condition_interval_is_students_t_over_participants():
    """Values 1, 2, 3, 4 from four participants: mean 2.5, sd sqrt(5/3), half-width
    t(0.975, 3) sd / 2 = 3.1824 x 1.2910 / 2 = 2.0543 (tables of Student's t)."""
    f = _frame({(f"P{k}", "A", 6.0): float(k) for k in range(1, 5)})
    t = condition_table(participant_means(f))
    r = t[t["measure"] == "rms_heading_deg"].iloc[0]
    assert r["n_participants"] == 4 and r["mean"] == pytest.approx(2.5)
    assert r["sd"] == pytest.approx(np.sqrt(5 / 3))
    assert r["ci_hi"] - r["mean"] == pytest.approx(2.0543, abs=1e-3)
    assert set(t["measure"]) == {"rms_heading_deg"}          # empty measures are left out


def test_each_participant_counts_once_per_condition():
    f = pd.concat([_frame({("P1", "A", 6.0): 1.0, ("P2", "A", 6.0): 3.0}),
                   _frame({("P1", "A", 6.0): 1.0}), _frame({("P1", "A", 6.0): 1.0})])
    r = condition_table(participant_means(f)).iloc[0]
    assert r["n_participants"] == 2 and r["mean"] == pytest.approx(2.0)


def test_friedman_statistic_matches_its_formula():
    """Four participants who all rank three conditions the same way: rank sums 4, 8, 12,
    chi^2 = 12 / (n k (k + 1)) sum R^2 - 3 n (k + 1) = 0.25 x 224 - 48 = 8.0."""
    vals = {}
    for k in range(4):
        for j, (ship, lead) in enumerate((("A", 6.0), ("B", 14.0), ("C", 21.0))):
            vals[(f"P{k}", ship, lead)] = 1.0 + j + 0.1 * k
    t = compare_conditions(participant_means(_frame(vals)))
    r = t[t["measure"] == "rms_heading_deg"].iloc[0]
    assert r["test"] == "Friedman" and r["k_conditions"] == 3 and r["n_participants"] == 4
    assert r["statistic"] == pytest.approx(8.0)
    assert pd.isna(t[t["measure"] == "tlx_weighted"].iloc[0]["test"])


def test_learning_slope_is_least_squares():
    f = _frame({(f"P{k}", "A", 6.0): 0.0 for k in range(2)})
    rows = pd.concat([f.assign(position=p, rms_heading_deg=3.0 - 0.5 * p + 0.01 * i)
                      for p in (1, 2, 3) for i in range(2)])
    table, slope = learning_table(rows)
    assert list(table["position"]) == [1, 2, 3]
    assert slope["statistic"] == pytest.approx(-0.5, abs=1e-9)


def test_study_page_answers_per_condition(tmp_path):
    """A 3-participant, 2-ship virtual study through batch and analyze --report: the
    page has the per-condition table, comparisons and figures; the CSVs agree with the
    trials' own analyze --json figures; practice trials are left out; the mean
    describing function of each condition is the virtual operator's within 1.5 dB at
    the crossover region."""
    from shiphandling.shipdata.ships import load_ship
    from shiphandling.sim.operator_params import McRuerParams

    (tmp_path / "p.toml").write_text(STUDY)
    run = [sys.executable, "main.py"]
    subprocess.run(run + ["batch", "--protocol", str(tmp_path / "p.toml"), "--participants", "3",
                          "--out", str(tmp_path / "s"), "--workers", "2"], check=True,
                   capture_output=True)
    out = subprocess.run(run + ["analyze", str(tmp_path / "s"), "--report", str(tmp_path / "r"),
                                "--json"], check=True, capture_output=True, text=True)
    trials = [t for t in json.loads(out.stdout) if t["block"] == "main"]
    page = (tmp_path / "r" / "index.html").read_text()
    for needle in ("per condition, across participants", "Friedman", "lead_against_need.png",
                   "describing_function_by_condition.png", "study_conditions.csv"):
        assert needle in page, needle
    table = pd.read_csv(tmp_path / "r" / "study_conditions.csv")
    for ship in ("A10-4", "E10-10"):
        mine = [t["rms_heading_deg"] for t in trials if t["ship"] == ship]
        r = table[(table["ship"] == ship) & (table["measure"] == "rms_heading_deg")].iloc[0]
        assert r["n_participants"] == 3 == len(mine)
        assert r["mean"] == pytest.approx(np.mean(mine))
        assert r["required_lead_deg"] == pytest.approx(-trials[[t["ship"] for t in trials]
                                                               .index(ship)]["theta_c_deg"])
    tests = pd.read_csv(tmp_path / "r" / "study_comparisons.csv")
    assert (tests["test"] == "Wilcoxon signed-rank").any()
    dfc = pd.read_csv(tmp_path / "r" / "study_describing_function.csv")
    for ship in ("A10-4", "E10-10"):
        op = McRuerParams(remnant_rms_rad=0.0).build(load_ship(ship))
        g = dfc[(dfc["ship"] == ship) & dfc["omega"].between(0.1, 0.3)]
        true_db = 20 * np.log10(np.abs(op.describing_function(g["omega"].to_numpy())))
        assert np.max(np.abs(g["gain_db"].to_numpy() - true_db)) < 1.5, ship


def test_default_study_spans_the_lead_ships_need():
    """The shipped default protocol is a small version of the thesis's experiment:
    several ships from easy to hard (-theta_c from under 10 to about 30 deg), in a
    counterbalanced order, long enough to identify each (10 minutes)."""
    from shiphandling.experiments.protocol import DEFAULT_PROTOCOL, load_protocol
    from shiphandling.sim.frequency import phase_compensation

    study = load_protocol(DEFAULT_PROTOCOL())
    main = [s for s in study.trials_for("P001") if not s.practice]
    need = sorted(-phase_compensation(s.ship).theta_c * 180 / np.pi for s in main)
    assert len(main) >= 4 and need[0] < 10 and need[-1] >= 28
    assert all(s.duration_s >= 600 for s in main)
    firsts = {study.trials_for(f"P00{k}")[1].trial for k in range(1, 5)}
    assert len(firsts) == 4                       # each participant starts with another ship


def _four_participants(last_operator: str):
    """A10-10, heavy sea, 10 min: participants P1-P3 steer as a linear McRuer operator
    with remnant, P4 as ``last_operator`` (test operators of tests/synthetic_operators)."""
    from dataclasses import replace

    from synthetic_operators import simulate_many

    linear = simulate_many("mcruer", "A10-10", 600.0, [1, 2, 3], 1.25, "heavy")
    last = simulate_many(last_operator, "A10-10", 600.0, [4], 1.0 if last_operator != "mcruer"
                         else 1.25, "heavy")
    analyses = []
    for i, r in enumerate(linear + last, start=1):
        a = r["analysis"]
        a.spec = replace(a.spec, participant=f"P{i}", trial="A10-10")
        analyses.append(a)
    return analyses


def test_a_relay_helmsman_is_left_out_of_the_loop_statistics_and_said_so(tmp_path):
    """One of four participants' trials replaced by a relay helmsman moved the condition's
    mean phase margin and lead with n_participants still 4, and the page showed no flag.
    Now the relay trial (flagged nonlinear) is left out of crossover, margin and lead,
    with the count and the reason; its rms heading error still counts."""
    from shiphandling.analysis.helmsman.report import study_statistics_section
    from shiphandling.analysis.helmsman.study_stats import inclusion_table, trial_rows

    relay = _four_participants("relay")
    assert "nonlinear" in relay[3].flags
    rows = trial_rows(relay)
    table = condition_table(participant_means(rows)).set_index("measure")
    three = rows[rows.participant != "P4"]
    for m in ("phase_margin_deg", "helmsman_lead_deg", "crossover_rad_s"):
        assert table.loc[m, "n_participants"] == 3
        assert table.loc[m, "mean"] == pytest.approx(three[m].mean())
    assert table.loc["rms_heading_deg", "n_participants"] == 4
    inclusion = inclusion_table(rows).iloc[0]
    assert (inclusion.trials, inclusion.used, inclusion.excluded_nonlinear) == (4, 3, 1)
    assert rows.set_index("participant").loc["P4", "excluded"] == "nonlinear"
    assert relay[3].to_dict(arrays=False)["excluded_from_study"] == "nonlinear"
    html = study_statistics_section(relay, tmp_path)
    assert "3 of 4" in html and "1 nonlinear left out" in html
    csv = pd.read_csv(tmp_path / "study_inclusion.csv")
    assert csv.loc[0, "excluded_nonlinear"] == 1 and csv.loc[0, "used"] == 3
    used = [a for a in relay if "nonlinear" not in a.flags]
    assert csv.loc[0, "used_imprecise"] == sum("crossover_imprecise" in a.flags for a in used)
    # let the flag in: the relay's margin as measured enters (four participants again)
    from shiphandling.analysis.helmsman.trial import AnalysisOptions

    for a in relay:
        a.options = AnalysisOptions(include_flagged=("nonlinear",))
    rows = trial_rows(relay)        # the relay has no bounded interval either: still out
    assert rows.set_index("participant").loc["P4", "excluded"] == "interval_unbounded"
    for a in relay:                 # nor does the local estimate identify its loop
        a.options = AnalysisOptions(include_flagged=("nonlinear", "interval_unbounded"))
    assert trial_rows(relay).set_index("participant").loc["P4", "excluded"] == \
        "loop_unidentified"
    for a in relay:
        a.options = AnalysisOptions(include_flagged=("nonlinear", "interval_unbounded",
                                                     "loop_unidentified"))
    rows = trial_rows(relay)
    table = condition_table(participant_means(rows)).set_index("measure")
    assert table.loc["phase_margin_deg", "n_participants"] == 4
    as_measured = relay[3].loop_as_measured.phase_margin_deg
    assert rows.set_index("participant").loc["P4", "phase_margin_deg"] == \
        pytest.approx(as_measured)
    with pytest.raises(ValueError, match="--include-flagged implausible_loop: not a flag"):
        AnalysisOptions(include_flagged=("implausible_loop",))


def test_a_trial_without_a_crossover_is_counted_as_left_out_not_dropped_silently():
    from shiphandling.analysis.helmsman.study_stats import (
        exclusion_reason,
        excluded_text,
        inclusion_table,
    )

    d = {"flags": [], "crossover_rad_s": float("nan"), "withheld": {}}
    assert exclusion_reason(d) == "no_crossover"
    assert exclusion_reason({**d, "flags": ["trial_too_short", "crossover_below_band"]}) \
        == "trial_too_short"
    rows = pd.DataFrame({"participant": ["P1", "P2"], "ship": "A", "sea": "s",
                         "instruments": "all", "required_lead_deg": 10.0,
                         "flags": "", "excluded": ["", "no_crossover"]})
    row = inclusion_table(rows).iloc[0]
    assert (row.trials, row.used) == (2, 1) and excluded_text(row) == "1 no crossover"
