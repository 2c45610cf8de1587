"""Issue 36: participant models validated where the truth is known, `study predict` on the
default study, `replay --model`, and the bad inputs they name.

The planted participants are sim.population's human-limited helmsmen; the truth of a
held-out ship is their planted operator adapted to it (its describing function with the
ship model; the mean rms of 16 trials of it), not one noisy trial."""
import json
import shutil

import pytest
from helpers import run_cli
from planted_participants import loso, people_of, planted_trials, sea_of, ships_of

from shiphandling.experiments.participant_study import cross_validate

FAMILY = ["A10-4", "A10-10", "E10-5", "A10-20", "E10-15"]     # need 6-26 deg of lead
UNSURE = ("need_extrapolated", "lead_beyond_shown", "margin_not_shown", "prediction_imprecise")


@pytest.fixture(scope="module")
def held_out():
    """4 planted participants x 5 ships in the broadband heavy-120 sea (not the default
    study's), every ship left out in turn."""
    people, sea = people_of(4), sea_of("heavy-120")
    ev = planted_trials(people, ships_of(FAMILY), sea)
    return loso(ev, people, sea, draws=40, truth_seeds=16)


def _inside(rows):
    """The predictions that claim to be sharp: none of the flags that say otherwise."""
    return [r for r in rows if r["predictable"] and not set(UNSURE) & set(r["flags"])]


def test_held_out_ships_are_predicted_within_the_issue_s_targets(held_out):
    """Crossover within 10 %, margin and lead within 5 deg, rms heading error within 20 %
    where the outcome is certain (kept or lost in at least 95 % of the draws) and the
    remnant's estimate is not in doubt, for every prediction that no flag marks as
    extrapolated or imprecise. (In this heavy sea most trials are lost; the measurement
    of docs/prediction.md has the kept ones of the other seas.)"""
    assert all(r["predictable"] for r in held_out), [r["reason"] for r in held_out]
    rows = _inside(held_out)
    assert len(rows) >= 12
    for r in rows:
        p, t = r["prediction"], r["truth"]
        where = (r["participant"], r["ship"])
        assert p["crossover_rad_s"][0] == pytest.approx(t["crossover_rad_s"], rel=0.10), where
        assert p["phase_margin_deg"][0] == pytest.approx(t["phase_margin_deg"], abs=5.0), where
        assert p["helmsman_lead_deg"][0] == pytest.approx(t["helmsman_lead_deg"], abs=5.0), where
    certain = [r for r in rows if not {"outcome_uncertain", "remnant_uncertain"} & set(r["flags"])]
    assert len(certain) >= 4
    for r in certain:
        assert r["prediction"]["rms_heading_deg"][0] == pytest.approx(
            r["truth"]["rms_heading_deg"], rel=0.20), (r["participant"], r["ship"])


def test_loss_of_control_is_predicted_where_it_is_certain(held_out):
    """Where the planted operator loses every trial or none, the predicted probability
    says so (within 0.3)."""
    sure = [r for r in _inside(held_out) if r["truth"]["p_lost"] in (0.0, 1.0)]
    assert len(sure) >= 6
    for r in sure:
        assert abs(r["p_lost"][0] - r["truth"]["p_lost"]) <= 0.3, (r["participant"], r["ship"])


def test_the_intervals_hold_the_truth_of_most_held_out_ships(held_out):
    """Over every prediction made (flagged or not: choosing the sharp ones would select
    the intervals that happened to come out narrow), the 95 % intervals hold the truth
    of at least 85 % (the measurement of docs/prediction.md: 94-100 %)."""
    rows = [r for r in held_out if r["predictable"]]
    for name in ("crossover_rad_s", "phase_margin_deg", "helmsman_lead_deg"):
        inside = [r["prediction"][name][1] <= r["truth"][name] <= r["prediction"][name][2]
                  for r in rows]
        assert sum(inside) >= 0.85 * len(inside), name


def test_margin_and_lead_intervals_carry_the_model_s_own_error(held_out):
    """However closely a participant's draws agree, a predicted margin's and lead's 95 %
    interval is at least +-1.96 MODEL_ERROR_SD_DEG wide (the error pooling cannot
    average away, docs/prediction.md), around its median."""
    from scipy.stats import norm

    from shiphandling.analysis.helmsman.participant_model import MODEL_ERROR_SD_DEG

    floor = norm.ppf(0.975) * MODEL_ERROR_SD_DEG
    for r in (r for r in held_out if r["predictable"]):
        for name in ("phase_margin_deg", "helmsman_lead_deg"):
            mid, lo, hi = r["prediction"][name]
            assert lo < mid < hi and min(mid - lo, hi - mid) >= floor - 1e-9, (r["ship"], name)


def test_extrapolation_beyond_the_fitted_ships_is_flagged(held_out):
    """Leaving out the easiest ship (6 deg; the next needs 14) asks the model for a need
    more than 5 deg outside what it was fitted on: every such prediction says so. Interior
    ships are flagged only where the participant's other trials left a gap (a withheld
    loop), so most are not."""
    interior = []
    for r in held_out:
        if r["ship"] == "A10-4":
            assert "need_extrapolated" in r["flags"], r["participant"]
        elif r["ship"] in ("A10-10", "E10-5", "A10-20"):
            interior.append("need_extrapolated" not in r["flags"])
    assert sum(interior) >= 0.75 * len(interior)


def test_relay_helmsmen_are_not_predictable_rather_than_predicted():
    people, sea = people_of(2, style="bangbang"), sea_of("heavy")
    ev = planted_trials(people, ships_of(FAMILY[:3]), sea)
    rows, summary = cross_validate(ev, draws=4)
    assert rows and all(r["measure"] is None for r in rows)
    assert all("nonlinear" in r["reason"] for r in rows)
    assert all(s["n"] == 0 for s in summary)


@pytest.fixture(scope="module")
def default_study(default_study_copy):
    return default_study_copy[0]


def test_study_predict_on_the_default_study_shows_the_cross_validation(default_study, tmp_path):
    p = run_cli("study", "predict", default_study, "--ship", "E10-15", "--draws", "16",
                "--out", tmp_path / "page")
    assert p.returncode == 0, p.stderr
    assert "prediction on E10-15 in heavy" in p.stdout
    assert "leave-one-ship-out cross-validation" in p.stdout
    for who in ("virtual-1", "virtual-4"):
        assert who in p.stdout
    page = (tmp_path / "page" / "index.html").read_text()
    assert "Cross-validation (leave one ship out)" in page and "cross_validation.png" in page
    assert (tmp_path / "page" / "cross_validation.png").read_bytes()[:4] == b"\x89PNG"
    d = json.loads((tmp_path / "page" / "prediction.json").read_text())
    summary = {s["measure"]: s for s in d["cross_validation"]["summary"]}
    assert summary["crossover_rad_s"]["n"] >= 10 and summary["rms_heading_deg"]["n"] == 16
    # the default study's participants keep their crossover within 10 % on held-out ships
    assert summary["crossover_rad_s"]["within_target"] >= 0.9 * summary["crossover_rad_s"]["n"]
    for pred in d["predictions"]:
        lo, hi = pred["phase_margin_ci_deg"]
        assert lo <= pred["phase_margin_deg"] <= hi and 0.0 <= pred["p_lost"] <= 1.0
    # the condition's mean carries the model's own error too: the participants share it
    from scipy.stats import norm

    from shiphandling.analysis.helmsman.participant_model import MODEL_ERROR_SD_DEG

    for name in ("phase_margin_deg", "helmsman_lead_deg"):
        mid, lo, hi = d["per_condition"][name]
        assert min(mid - lo, hi - mid) >= norm.ppf(0.975) * MODEL_ERROR_SD_DEG - 1e-9, name


def test_study_predict_json_carries_models_and_intervals(default_study, tmp_path):
    p = run_cli("study", "predict", default_study, "--ship", "A10-10", "--participant", "virtual-2",
                "--draws", "8", "--json", "--out", tmp_path / "p")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert list(d["participants"]) == ["virtual-2"]
    m = d["participants"]["virtual-2"]
    assert m["predictable"] and len(m["margin_aimed_ci_deg"]) == 2
    assert [x["participant"] for x in d["predictions"]] == ["virtual-2"]
    assert d["predictions"][0]["draws"] == 8


def _one_line_error(p, *words):
    assert p.returncode == 2, (p.stdout, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in p.stderr, p.stderr
    for w in words:
        assert w in lines[0], lines[0]


def test_bad_inputs_get_one_line_errors(default_study, tmp_path):
    _one_line_error(run_cli("study", "predict", default_study, "--ship", "Z99-1"), "Z99-1")
    _one_line_error(run_cli("study", "predict", default_study, "--ship", "A10-10",
                            "--participant", "nobody"), "nobody")
    _one_line_error(run_cli("study", "predict", tmp_path / "missing", "--ship", "A10-10"),
                    "not a study folder")
    one = tmp_path / "one-each"
    for person in ("virtual-1", "virtual-2"):
        trial = next((default_study / person).glob("*-main-A10-10"))
        shutil.copytree(trial, one / person / trial.name)
    _one_line_error(run_cli("study", "predict", one, "--ship", "A10-10"), "at most one main trial")


def test_a_participant_with_no_identifiable_trial_is_a_one_line_error(tmp_path):
    """Calm water: nothing excites the loop, so no trial identifies it."""
    proto = tmp_path / "calm.toml"
    proto.write_text('[study]\nname = "calm"\norder_seed = 1\n[defaults]\nsea = "calm"\n'
                     'duration_s = 300.0\nrun_in_s = 30.0\n[virtual]\nkind = "human"\n'
                     'population_seed = 3\n[[block]]\nname = "main"\n'
                     '[[block.trial]]\nname = "a"\nship = "A10-4"\n'
                     '[[block.trial]]\nname = "b"\nship = "A10-10"\n')
    out = tmp_path / "calm"
    assert run_cli("simulate", "--protocol", proto, "--participant", "P001", "--out", out).returncode == 0
    _one_line_error(run_cli("study", "predict", out, "--ship", "A10-10", "--participant", "P001"),
                    "P001", "no participant can be modelled")


def test_replay_model_checks_the_fit_closed_loop(default_study):
    trial = next((default_study / "virtual-2").glob("*-main-A10-10"))
    p = run_cli("replay", trial, "--model", "--model-seeds", "3", "--json")
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    # a kept trial dominated by the disturbance: the fitted operator reproduces the heading
    assert d["vaf_heading"] > 0.5 and d["seeds"] == 3 and len(d["runs"]) == 3
    assert d["predicted"]["rms_heading_deg"]["median"] == pytest.approx(
        d["measured"]["rms_heading_deg"], rel=0.3)
    text = run_cli("replay", trial, "--model", "--model-seeds", "2").stdout
    assert "VAF without remnant" in text and "rms heading error: recorded" in text
    # the fit's line names its model and the lags it leaves out (it printed "TI 1e-09 s")
    assert f"fit ({d['fit']['model']}):" in text and "1e-09" not in text
    _one_line_error(run_cli("replay", trial, "--model", "--ship", "A10-4"), "--model", "--ship")


def test_open_loop_replay_on_another_ship_says_so(default_study):
    trial = next((default_study / "virtual-2").glob("*-main-A10-10"))
    p = run_cli("replay", trial, "--ship", "A10-4")
    assert p.returncode == 0 and "open loop" in p.stdout
    assert json.loads(run_cli("replay", trial, "--ship", "A10-4", "--json").stdout)["open_loop"] is True


def test_the_models_are_stored_beside_the_study_and_exported(default_study, tmp_path):
    """study predict leaves participant_models.csv in the study (a --participant run
    replaces only that row); export copies it, typed by the data dictionary."""
    import pandas as pd

    assert run_cli("study", "predict", default_study, "--ship", "A10-10", "--draws", "4",
                   "--out", tmp_path / "a").returncode == 0
    assert run_cli("study", "predict", default_study, "--ship", "A10-10", "--draws", "4",
                   "--participant", "virtual-3", "--out", tmp_path / "b").returncode == 0
    stored = pd.read_csv(default_study / "participant_models.csv")
    assert list(stored["participant"]) == [f"virtual-{k}" for k in range(1, 5)]
    p = run_cli("export", default_study, "--format", "csv,parquet", "--out", tmp_path / "x")
    assert p.returncode == 0, p.stderr
    package = json.loads((tmp_path / "x" / "datapackage.json").read_text())
    res = {r["name"]: r for r in package["resources"]}["participant-models"]
    fields = {f["name"]: f for f in res["schema"]["fields"]}
    assert fields["predictable"]["type"] == "boolean" and fields["margin_aimed_deg"]["unit"] == "deg"
    back = pd.read_parquet(tmp_path / "x" / "participant_models.parquet")
    assert list(back.columns) == list(fields) and back["margin_aimed_deg"].dtype == "float64"
    assert back["margin_aimed_deg"].tolist() == pytest.approx(stored["margin_aimed_deg"].tolist())


def test_the_study_page_links_the_predictions(tmp_path):
    """The study page analyze draws lists every prediction page under report/prediction."""
    from shiphandling.analysis.report.study_page import write_study_page

    report = tmp_path / "report"
    for name in ("E10-20-heavy", "A10-10-calm"):
        (report / "prediction" / name).mkdir(parents=True)
        (report / "prediction" / name / "index.html").write_text("<html></html>")
    page = write_study_page([], 3, report).read_text()
    assert "prediction/E10-20-heavy/index.html" in page and "prediction/A10-10-calm/index.html" in page
    assert "Participant models predicted" not in write_study_page([], 3, tmp_path / "none").read_text()


def test_local_workers_predict_the_same_trials():
    """The predicted trials of local worker processes are those of one process, to the bit."""
    from shiphandling.analysis.helmsman.participant_model import fit_participant
    from shiphandling.experiments.prediction import Condition, predict

    people, sea = people_of(2), sea_of("heavy")
    ev = planted_trials(people, ships_of(FAMILY[:3]), sea)
    requests = [(fit_participant(ev[p.id], p.id), Condition(ships_of(["E10-15"])[0], sea))
                for p in people]
    one, two = predict(requests, 6), predict(requests, 6, workers=2)
    for a, b in zip(one, two):
        assert (a.samples["rms_heading_deg"] == b.samples["rms_heading_deg"]).all()
        assert a.values == b.values and a.flags == b.flags
