"""Whole-trial analysis, the analyze CLI, reports, the catalogue and the chart."""
import json

import numpy as np
import pytest
from helpers import run_cli

from shiphandling.analysis.helmsman.chart import difficulty_grid, k_nd_for_width
from shiphandling.analysis.helmsman.scores import course_keeping_scores, rudder_reversals
from shiphandling.analysis.helmsman.trial import AnalysisOptions, analyze_trial
from shiphandling.experiments import kinds
from shiphandling.experiments.catalogue import Catalogue
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.frequency import phase_compensation
from shiphandling.sim.units import DEG

REQUIRED = ("trial", "ship", "theta_c_deg", "omega_theta_c", "crossover_rad_s",
            "phase_margin_deg", "helmsman_lead_deg", "rms_heading_deg", "rms_rudder_deg",
            "coherence_mean", "omega", "gain_db", "phase_deg", "coherence")


@pytest.fixture(scope="module")
def study(default_study_copy):
    out, stdout = default_study_copy
    assert "report:" in stdout
    (out.parent / f"{out.name}-run-stdout.txt").write_text(stdout)
    return out


def run_stdout(study) -> str:
    return (study.parent / f"{study.name}-run-stdout.txt").read_text()


def test_make_run_job_ends_with_a_report(study):
    """The default study (4 virtual participants x practice + 4 ships) ends with a page
    per trial and a study page answering per ship, across participants."""
    report = study / "report" / "index.html"
    assert report.exists()
    html = report.read_text()
    assert "A10-10" in html and "scores.png" in html and "lead_against_need.png" in html
    assert "per condition, across participants" in html and "Friedman" in html
    pages = list((study / "report").glob("*/index.html"))
    assert len(pages) == 20
    for page in pages:
        for png in ("time.png", "spectra.png", "describing_function.png", "open_loop.png"):
            f = page.parent / png
            assert f.read_bytes()[:4] == b"\x89PNG" and png in page.read_text()


def test_analyze_json_fields_and_catalogue_scores(study):
    p = run_cli("analyze", study, "--json")
    assert p.returncode == 0, p.stderr
    rows = {r["trial"]: r for r in json.loads(p.stdout) if r["participant"] == "virtual-1"}
    main = rows["A10-10"]
    assert all(k in main for k in REQUIRED)
    assert len(main["omega"]) == len(main["gain_db"]) == len(main["phase_deg"]) > 10
    assert main["theta_c_deg"] == pytest.approx(phase_compensation(load_ship("A10-10")).theta_c / DEG)
    assert 0.1 < main["crossover_rad_s"] < 0.2 and -30 < main["phase_margin_deg"] < 45
    with Catalogue(study) as cat:
        df = cat.frame()
    row = df[(df.trial == "A10-10") & (df.participant == "virtual-1")].iloc[0]
    assert row.rms_heading_deg == pytest.approx(main["rms_heading_deg"])
    assert row.crossover_rad_s == pytest.approx(main["crossover_rad_s"])
    listed = run_cli("trials", "list", study)
    assert f"{main['rms_heading_deg']:.4f}"[:5] in listed.stdout


def test_analyze_estimator_options(study):
    """--method multitaper / fc, --segment-s and --overlap reach the estimate, the JSON
    says what was used, and impossible settings are a note or a usage error."""
    trial = study / "virtual-1" / "02-main-A10-10"

    def one(*extra):
        p = run_cli("analyze", trial, "--json", *extra)
        assert p.returncode == 0, p.stderr
        return json.loads(p.stdout)[0]
    auto = one()
    assert auto["describing_function_method"] == "welch" and auto["segment_chosen_by"] == "record"
    assert auto["segment_s"] == pytest.approx(540 / 2.5)
    mt = one("--method", "multitaper")
    assert mt["describing_function_method"] == "multitaper" and mt["crossover_rad_s"] > 0
    fixed = one("--segment-s", "120", "--overlap", "0.5")
    assert fixed["segment_s"] == 120 and fixed["segment_chosen_by"] == "explicit"
    assert fixed["estimator_options"]["overlap"] == 0.5 and fixed["n_segments"] == 8
    assert fixed["lowest_resolvable_rad_s"] == pytest.approx(3 * 2 * np.pi / 120)
    assert any("multisine" in n for n in one("--method", "fc")["notes"])
    assert any("longer than the analysed record" in n for n in one("--segment-s", "5000")["notes"])
    bad = run_cli("analyze", trial, "--overlap", "1.5")
    assert bad.returncode == 2 and "--overlap" in bad.stderr and "Traceback" not in bad.stderr


def test_a_note_points_to_intervals_only_where_they_are_shown(study):
    """A withheld loop shows no interval: its crossover_imprecise note said "(see the
    intervals)" anyway (virtual-3's E10-20, the band's interval -225 to 232 deg)."""
    rows = json.loads(run_cli("analyze", study, "--json").stdout)
    pointing = [r for r in rows if any("see the intervals" in n for n in r["notes"])]
    assert pointing and any(r["withheld"] for r in rows)
    for r in pointing:
        assert not r["withheld"] and r["phase_margin_ci_deg"] is not None, (r["key"], r["notes"])
    # the local model's imprecise margins, where they are shown, carry the weak-sea caveat
    # (docs/analysis.md, "The second held-out set over 100 seeds"); withheld ones do not
    caveat = "outside their intervals more often than 5 %"
    for r in rows:
        imprecise = [n for n in r["notes"] if n.startswith("crossover_imprecise")]
        expected = r["loop_estimator"] == "local" and r in pointing
        assert all((caveat in n) == expected for n in imprecise), (r["key"], imprecise)
    assert any(caveat in n for r in pointing for n in r["notes"])


def test_short_practice_trial_reports_what_is_missing(study):
    p = run_cli("analyze", study / "virtual-1" / "01-practice-practice", "--json")
    r = json.loads(p.stdout)[0]
    assert r["rms_heading_deg"] is not None
    assert any("crossover" in n or "fit" in n for n in r["notes"])


def test_calm_trial_scores_but_no_describing_function(tmp_path):
    p = run_cli("simulate", "--ship", "A10-10", "--sea", "calm", "--duration", 300, "--out",
                tmp_path)
    assert p.returncode == 0, p.stderr
    a = run_cli("analyze", tmp_path, "--json")
    assert a.returncode == 0
    r = json.loads(a.stdout)[0]
    assert r["rms_heading_deg"] is not None and r["crossover_rad_s"] is None
    assert any("calm sea" in n for n in r["notes"])


def test_nan_samples_are_reported_rest_still_analysed(study, tmp_path):
    from shiphandling.experiments.trial_log import read_trial

    log = read_trial(study / "virtual-1" / "02-main-A10-10")
    f = log.frame.copy()
    f.loc[3000, "heading_error_deg"] = np.nan
    a = analyze_trial(f, kinds.spec_from_meta(log.meta), log.meta).to_dict()
    assert a["rms_heading_deg"] is not None and a["crossover_rad_s"] is None
    assert any("NaN" in n for n in a["notes"])


def test_corrupt_log_in_a_study_does_not_stop_the_others(study, tmp_path):
    import shutil

    copy = tmp_path / "s"
    shutil.copytree(study, copy, ignore=shutil.ignore_patterns("report"))
    (copy / "virtual-1" / "01-practice-practice" / "trial.json").write_text("{not json")
    p = run_cli("analyze", copy)
    assert p.returncode == 1 and "A10-10" in p.stdout      # the rest analysed; exit 1: skipped one
    assert "skipped:" in p.stderr and "01-practice-practice" in p.stderr
    assert "not valid JSON" in p.stderr and "Traceback" not in p.stderr


def test_scores_against_hand_computed_values():
    import pandas as pd

    t = np.arange(1200) * 0.05
    err = 3 * np.sin(2 * np.pi * t / 20)
    f = pd.DataFrame({"heading_error_deg": err, "rudder_deg": 5 * np.sin(2 * np.pi * t / 20),
                      "helm_cmd_deg": np.zeros_like(t), "yaw_rate_degps": np.ones_like(t)})
    s = course_keeping_scores(f, 0.05, tolerance_deg=2.0)
    assert s.rms_heading_deg == pytest.approx(3 / np.sqrt(2), rel=1e-3)
    assert s.rudder_reversals_per_min == pytest.approx(rudder_reversals(f.rudder_deg) / 1.0)
    assert rudder_reversals(f.rudder_deg) == 6          # 3 periods of 20 s in 60 s
    frac = np.mean(np.abs(err) > 2)
    assert s.fraction_outside_tolerance == pytest.approx(frac)
    assert s.rms_yaw_rate_degps == 1.0


def _reversals_sample_by_sample(x, hysteresis_deg):
    """The definition, one sample at a time, written as the list of confirmed extremes (a
    rising or falling move ends at the extreme the rudder then leaves by more than the
    hysteresis)."""
    rising, extreme, extremes = None, x[0], []
    for v in x:
        if rising is None:
            if abs(v - x[0]) > hysteresis_deg:
                rising, extreme = v > x[0], v
        elif (v > extreme) == rising and v != extreme:
            extreme = v
        elif abs(extreme - v) > hysteresis_deg:
            extremes.append(extreme)
            rising, extreme = not rising, v
    return len(extremes)


def test_rudder_reversals_over_turning_points_count_as_sample_by_sample():
    """Random walks, with flat stretches (rounded to 0.1 or 1 deg) and hysteresis 0, 0.5
    and 2 deg, and a rate-limited rudder: the same count as the definition."""
    rng = np.random.default_rng(5)
    for _ in range(2000):
        x = np.cumsum(rng.standard_normal(int(rng.integers(2, 80))) * rng.uniform(0.1, 3))
        x = np.round(x, int(rng.integers(0, 2)))
        h = float(rng.choice([0.0, 0.5, 2.0]))
        assert rudder_reversals(x, h) == _reversals_sample_by_sample(x.tolist(), h), (x, h)
    t = np.arange(12000) * 0.05
    rudder = np.clip(np.cumsum(np.clip(np.diff(20 * np.sin(0.3 * t) * np.sin(0.05 * t),
                                               prepend=0), -0.15, 0.15)), -35, 35)
    assert rudder_reversals(rudder) == _reversals_sample_by_sample(rudder.tolist(), 0.5) > 10


def test_chart_relation_and_contours():
    for w, k in zip((5, 10, 15, 20, 25), (-2.24, -1.30, -0.93, -0.73, -0.60)):
        assert k_nd_for_width(w) == pytest.approx(k)
    g = difficulty_grid(L_over_V=[5, 10, 25, 50], widths=[5, 10, 25])
    # the D-series ships of Table 2.3 lie on this chart (same T2', T3', TE)
    for name, (a, b) in {"D5-10": (1, 0), "D10-25": (2, 1), "D50-5": (0, 3)}.items():
        assert g.theta_c_deg[a, b] == pytest.approx(phase_compensation(load_ship(name)).theta_c / DEG,
                                                    abs=0.3)
    assert np.all(np.diff(-g.theta_c_deg, axis=0) > 0)   # wider loop, more lead
    assert np.all(np.diff(-g.theta_c_deg, axis=1) < 0)   # longer L/V, less lead


def test_chart_cli(tmp_path):
    p = run_cli("chart", "limits", "--out", tmp_path / "c.png", "--ship", "E10-10")
    assert p.returncode == 0 and (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"
    bad = run_cli("chart", "limits", "--out", tmp_path / "c.png", "--T2", "-1")
    assert bad.returncode == 2 and "T2" in bad.stderr


# ------------------------------------------- the default study's participants (issue 37)
def _designed_loop(meta):
    """Crossover (rad/s), phase margin and lead (deg) of the steering law a participant's
    recorded traits adapt to the trial's ship (sim.human_operators.adapt) times the
    ship and gear (python-control): what the identification should find."""
    import control

    from shiphandling.analysis.ship_response import plant_tf
    from shiphandling.sim.human_operators import adapt
    from shiphandling.sim.ship import ShipParams
    from shiphandling.specs.operators import operator_from_dict

    traits = operator_from_dict(meta["spec"]["operator"])
    ship = ShipParams.from_dict(meta["spec"]["ship"])
    law = adapt(traits, ship, meta["spec"]["dt"])
    w = np.logspace(-2.5, 0.5, 6000)
    loop = law.describing_function(w) * control.frequency_response(plant_tf(ship), w).complex.ravel()
    k = int(np.argmax(np.abs(loop) < 1))
    margin = (180 + np.degrees(np.angle(loop[k])) + 180) % 360 - 180
    return traits, w[k], margin, np.degrees(law.lead_rad)


def test_the_default_study_is_steered_by_human_limited_participants(study):
    """Each headless participant is their own draw from the seeded population, recorded
    in the sidecar; the loop the analysis reports for each trial is the one that
    participant's traits design for that ship (within the trial's 95 % intervals), and
    the lead on the ship needing 30 deg stays at the participants' own limits instead of
    the ideal operator's 59 deg."""
    from shiphandling.analysis.helmsman.study_stats import HUMAN_LEAD_LIMIT_DEG
    from shiphandling.experiments.trial_log import read_trial

    p = run_cli("analyze", study, "--json")
    rows = [r for r in json.loads(p.stdout) if r["block"] == "main"]
    assert len(rows) == 16
    lead_max, leads = {}, []
    for r in rows:
        meta = read_trial(study / r["key"]).meta
        traits, wc, margin, lead = _designed_loop(meta)
        number = int(r["participant"].split("-")[1])
        assert traits.kind == "human" and traits.drawn_as == f"population 2026, participant {number}"
        lead_max[r["participant"]] = np.degrees(traits.lead_max_rad)
        if r["withheld"]:
            continue
        lo, hi = r["crossover_ci_rad_s"]
        assert lo <= wc <= hi, (r["key"], wc, r["crossover_ci_rad_s"])
        lo, hi = r["phase_margin_ci_deg"]
        assert lo <= margin <= hi, (r["key"], margin, r["phase_margin_ci_deg"])
        lo, hi = r["helmsman_lead_ci_deg"]
        assert lo <= lead <= hi and lead <= lead_max[r["participant"]] + 1e-9, r["key"]
        if r["ship"] == "E10-20":
            leads.append(r["helmsman_lead_deg"])
    assert len(set(lead_max.values())) == 4 and all(10 <= v <= 60 for v in lead_max.values())
    mean_lead, half = np.mean(leads), 2 * np.std(leads, ddof=1) / np.sqrt(len(leads))
    assert mean_lead - half <= np.mean(list(lead_max.values())) <= HUMAN_LEAD_LIMIT_DEG
    conditions = (study / "report" / "study_conditions.csv")
    import pandas as pd

    table = pd.read_csv(conditions)
    lead_row = table[(table.ship == "E10-20") & (table.measure == "helmsman_lead_deg")].iloc[0]
    assert len(leads) >= 2                 # the rest withheld, each with its reason
    assert lead_row.n_participants == len(leads)
    assert lead_row["mean"] == pytest.approx(np.mean(leads))


def test_run_ends_with_a_per_ship_summary_and_condensed_notes(study):
    out = run_stdout(study)
    lines = out.splitlines()
    assert len(lines) < 50, len(lines)                     # was 105 for this study
    practice = [ln for ln in lines if "01-practice-practice" in ln]
    assert len(practice) == 4 and all("not analysed for the loop" in ln for ln in practice)
    assert not any(ln.startswith("    note:") for ln in lines)
    noted = [ln for ln in lines if ln.startswith("    [")]
    assert noted and len(noted) == len(set(noted))
    start = lines.index(next(ln for ln in lines if ln.startswith("per ship")))
    table = {ln.split()[0]: ln for ln in lines[start + 2:start + 6]}
    assert list(table) == ["A10-4", "A10-10", "E10-10", "E10-20"]   # by the lead needed
    p = run_cli("analyze", study, "--json")
    lost, imprecise = {}, {}
    for r in json.loads(p.stdout):
        if r["block"] == "main":
            lost[r["ship"]] = lost.get(r["ship"], 0) + bool(r["scores"]["lost_control"])
            imprecise[r["ship"]] = imprecise.get(r["ship"], 0) + (
                "crossover_imprecise" in r["flags"] and r["excluded_from_study"] is None)
    for ship, row in table.items():
        assert row.endswith(f"{lost[ship]} of 4"), row
        # the trials the loop measures use that do not know |L| there to +-1 dB
        assert (f", {imprecise[ship]} imprecise" in row) == (imprecise[ship] > 0), row
    assert lost["E10-20"] >= 1 and lost["A10-4"] == 0
    assert sum(imprecise.values()) >= 1
    assert any(ln.startswith("imprecise: trials used whose |L|") for ln in lines)
    v = run_cli("analyze", study)                            # analyze: every note, as before
    assert v.stdout.count("    note:") > len(noted) and "per ship" in v.stdout


def test_loss_of_control_is_the_running_rms_of_the_limits_study():
    """A heading error of 0 for 100 s and then 20 deg: the 60-s running rms
    20 sqrt(x / 60) passes 15 deg once x = 33.75 s of the window are off course, so
    control is lost at 133.75 s (the window's end); a 10-deg error never loses it."""
    import pandas as pd

    dt = 0.05
    t = np.arange(0, 300, dt)
    for level, lost, at in ((20.0, True, 133.75), (10.0, False, float("nan"))):
        e = np.where(t < 100, 0.0, level)
        frame = pd.DataFrame({"heading_error_deg": e, "rudder_deg": 0.0 * e,
                              "helm_cmd_deg": 0.0 * e, "yaw_rate_degps": 0.0 * e})
        s = course_keeping_scores(frame, dt)
        assert s.lost_control is lost and s.max_window_rms_deg == pytest.approx(level)
        if lost:
            assert s.time_to_loss_s == pytest.approx(at, abs=1.01 * dt)
        else:
            assert np.isnan(s.time_to_loss_s)


def test_page_figures_are_rounded_to_what_they_carry(study):
    """"-0.003631 deg per trial" was printed for a slope whose interval spans +-0.05."""
    import re

    from shiphandling.analysis.report.rounding import with_interval

    assert with_interval(0.1764, 0.152, 0.200) == ("0.176", "[0.152, 0.200]")
    assert with_interval(-0.003631, -0.052, 0.045) == ("-0.004", "[-0.052, 0.045]")
    assert with_interval(29.04, 13.2, 44.1) == ("29", "[13, 44]")
    html = (study / "report" / "index.html").read_text()
    learning = re.search(r"Learning: rms heading error changes by ([^<]*)</p>", html).group(1)
    assert "95 % CI" in learning
    section = html[html.index("per condition, across participants"):html.index("Learning:")]
    cells = re.findall(r"<td>([-\d.]+)(?: <small>\[([-\d.]+), ([-\d.]+)\]</small>)?</td>", section)
    assert cells
    for mean, lo, hi in cells:
        if lo:                        # as many decimals as the interval's half-width needs
            places = len(mean.split(".")[1]) if "." in mean else 0
            half = (float(hi) - float(lo)) / 2
            assert 10 ** -places <= half < 10 ** (2 - places) + 1e-12, (mean, lo, hi)
        assert len(mean.replace("-", "").replace(".", "").lstrip("0")) <= 4, mean


def test_python_control_margins_agree_with_the_project_on_the_default_study(study):
    """describing_function_frd / measured_loop_frd passed every Welch bin up to Nyquist:
    control.margin found margins of -0.9 to +0.5 deg at 11-53 rad/s on every main trial
    of the default study (the noise outside the band crossing |L| = 1). On the analysed
    band it finds the crossover and margin the project reads from the same bins
    (``loop_estimator="band"``), within their intervals."""
    import control

    from shiphandling.analysis.control_interop import measured_loop_frd
    from shiphandling.experiments.kinds import spec_from_meta
    from shiphandling.experiments.trial_log import read_trial

    compared = resolved = 0
    for folder in sorted(study.glob("*/0*-main-*")):
        log = read_trial(folder)
        spec = spec_from_meta(log.meta)
        a = analyze_trial(log.frame, spec, log.meta,
                          options=AnalysisOptions(loop_estimator="band"))
        loop = a.loop
        if loop.phase_margin_ci_deg is None or loop.crossover_ci_rad_s is None:
            continue
        assert loop.estimator == "band"
        _, pm, _, wcp = control.margin(measured_loop_frd(a.df, spec.ship))
        lo, hi = loop.phase_margin_ci_deg
        assert lo - 1e-6 <= pm <= hi + 1e-6, (folder.name, pm, loop.phase_margin_deg, lo, hi)
        lo, hi = loop.crossover_ci_rad_s
        assert lo - 1e-9 <= wcp <= hi + 1e-9, (folder.name, wcp, loop.crossover_rad_s, lo, hi)
        if loop.crossover_resolved:          # +-1 dB around the crossing: the same reading
            assert abs(pm - loop.phase_margin_deg) < 1.5, (folder.name, pm, loop)
            resolved += 1
        compared += 1
        if compared == 1:                          # every bin: the noise's crossing
            _, _, _, w_all = control.margin(measured_loop_frd(a.df, spec.ship, all_bins=True))
            assert w_all > 2 * a.df.band[1]
    assert compared >= 12 and resolved >= 2
