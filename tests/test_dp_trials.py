"""DP trials end to end: protocol entries, simulate, logs, exact replay, analysis,
allocator comparison in batch, and the bad inputs the issue names."""
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from helpers import run_cli, write_protocol

from shiphandling.analysis.dp.trial import allocator_table, analyze_dp_trial, count_reversals
from shiphandling.experiments import kinds
from shiphandling.experiments.batch import batch_specs, participant_ids, run_batch
from shiphandling.experiments.catalogue import Catalogue
from shiphandling.experiments.kinds.dp.session import dp_columns
from shiphandling.experiments.trial_run import run_trial
from shiphandling.experiments.protocol import ProtocolError, load_protocol
from shiphandling.experiments.trial_log import SAMPLES, read_trial
from shiphandling.shipdata.dp import LAYOUT_FILES, load_dp_layout, load_vessel, load_weather
from shiphandling.sim.dp.allocation import make_allocator
from shiphandling.sim.dp.plant import run_dp

DP = ('[[block.trial]]\nname = "{n}"\nkind = "dp"\nallocator = "{a}"\n{extra}'
      'weather = "{w}"\nduration_s = {d}\nrun_in_s = 20.0\nstart_offset = [2.0, -1.0, 2.0]\n')


def dp_protocol(tmp_path, trials=(("conv", "conventional", ""), ("exp60", "explicit", "sector_deg = 60.0\n")),
                weather="moderate", duration=60.0, name="p.toml"):
    text = "".join(DP.format(n=n, a=a, extra=x, w=weather, d=duration) for n, a, x in trials)
    return write_protocol(tmp_path / name, text)


def test_protocol_dp_entries_resolve_vessel_layout_sector_and_weather(tmp_path):
    study = load_protocol(dp_protocol(tmp_path))
    conv, exp = study.trials_for("P001")
    assert conv.kind == exp.kind == "dp"
    assert exp.allocator_label == "explicit 60" and conv.allocator_label == "conventional"
    assert all(math.isclose(t.theta_max, math.radians(60)) for t in exp.layout.thrusters)
    assert exp.weather == load_weather("moderate") and exp.vessel == load_vessel("DP60")
    assert exp.eta0 == pytest.approx((2.0, -1.0, math.radians(2.0)))


def test_mixed_protocol_applies_defaults_by_kind(tmp_path):
    path = write_protocol(tmp_path / "p.toml",
                          '[[block.trial]]\nname = "ship"\nship = "A10-10"\n' +
                          DP.format(n="dp", a="qp", extra="", w="calm", d=30.0),
                          extra='[defaults]\nsea = "heavy"\nweather = "strong"\nduration_s = 40.0\n')
    course, dp = load_protocol(path).trials_for("P001")
    assert course.kind == "course" and course.sea.name == "heavy" and course.duration_s == 40.0
    assert dp.kind == "dp" and dp.weather.name == "calm" and dp.duration_s == 30.0


@pytest.mark.parametrize("trial,message", [
    (DP.format(n="x", a="simplex", extra="", w="calm", d=30.0), "allocator must be one of"),
    (DP.format(n="x", a="qp", extra="sector_deg = 120.0\n", w="calm", d=30.0), "sector_deg"),
    (DP.format(n="x", a="qp", extra="", w="hurricane", d=30.0), "unknown weather 'hurricane'"),
    (DP.format(n="x", a="qp", extra='vessel = "Titanic"\n', w="calm", d=30.0), "unknown vessel"),
    (DP.format(n="x", a="qp", extra='device = "mouse"\n', w="calm", d=30.0), "device must be one of"),
    (DP.format(n="x", a="qp", extra='layout = "outside.toml"\n', w="calm", d=30.0), "outside the hull"),
    (DP.format(n="x", a="qp", extra='layout = "stacked.toml"\n', w="calm", d=30.0), "rank-deficient"),
])
def test_bad_dp_entries_are_refused_naming_the_trial_and_key(tmp_path, trial, message):
    thr = '[[thruster]]\nname = "{n}"\nx = {x}\ny = {y}\ncenter_deg = 0.0\n'
    (tmp_path / "outside.toml").write_text(thr.format(n="a", x=45.0, y=0.0) +
                                          thr.format(n="b", x=-20.0, y=4.0) +
                                          thr.format(n="c", x=-20.0, y=-4.0))
    (tmp_path / "stacked.toml").write_text("".join(thr.format(n=n, x=0.0, y=0.0) for n in "abc"))
    path = write_protocol(tmp_path / "p.toml", trial)
    with pytest.raises(ProtocolError, match=message) as err:
        load_protocol(path)
    assert "trial[1] 'x'" in str(err.value)
    r = run_cli("simulate", "--protocol", path, "--out", tmp_path / "out")
    assert r.returncode == 2 and "Traceback" not in r.stderr and message.split()[0] in r.stderr
    assert not (tmp_path / "out").exists()


def test_simulated_dp_trial_logs_every_quantity_and_replays_exactly(tmp_path):
    path = dp_protocol(tmp_path)
    r = run_cli("simulate", "--protocol", path, "--out", tmp_path / "s", "--json")
    assert r.returncode == 0, r.stderr
    folders = [Path(x["path"]) for x in json.loads(r.stdout)]
    log = read_trial(folders[1])
    spec = load_protocol(path).trials_for("virtual-1")[1]
    assert tuple(log.frame.columns) == dp_columns(3) and log.status == "complete"
    assert log.meta["allocator"] == "explicit 60" and log.meta["helm"]["kind"] == "auto_dp"
    f = log.frame
    assert len(f) == spec.n_steps
    # the logged offsets are the position minus the target, and tau_act is (28) at the actual state
    assert np.allclose(f.position_offset_m, np.hypot(f.north_offset_m, f.east_offset_m))
    layout = spec.layout
    thrust = f[[f"thr{i}_thrust_N" for i in (1, 2, 3)]].to_numpy()
    ang = np.radians(f[[f"thr{i}_azimuth_deg" for i in (1, 2, 3)]].to_numpy())
    X, Y = thrust * np.cos(ang), thrust * np.sin(ang)
    xs, ys = np.array([t.x for t in layout.thrusters]), np.array([t.y for t in layout.thrusters])
    assert np.allclose(f.X_act_N, X.sum(1), atol=1e-6)
    assert np.allclose(f.N_act_Nm, (-X * ys + Y * xs).sum(1), atol=1e-4)
    for folder in folders:
        r = run_cli("replay", folder, "--check")
        assert r.returncode == 0 and "check passed" in r.stdout, r.stdout + r.stderr


def test_replay_check_fails_on_a_tampered_dp_log(tmp_path):
    res = run_trial(load_protocol(dp_protocol(tmp_path)).trials_for("P001")[0], tmp_path / "s")
    csv = Path(res["path"], SAMPLES)
    lines = csv.read_text().splitlines()
    cols = lines[0].split(",")
    row = lines[200].split(",")
    k = cols.index("X_cmd_N")
    row[k] = repr(float(row[k]) + 5000.0)
    lines[200] = ",".join(row)
    csv.write_text("\n".join(lines) + "\n")
    r = run_cli("replay", res["path"], "--check")
    # the edited file is not the one its sidecar recorded (issue 31), and the replay of
    # its commands differs from its positions
    assert r.returncode == 1 and "is not the file its sidecar recorded" in r.stderr
    d = json.loads(run_cli("replay", res["path"], "--check", "--json").stdout)
    assert d["exactness"]["verdict"] == "differs" and d["max_position_diff_m"] > 1e-9


def test_replay_with_another_allocator_and_bad_allocator(tmp_path):
    res = run_trial(load_protocol(dp_protocol(tmp_path)).trials_for("P001")[0], tmp_path / "s")
    r = run_cli("replay", res["path"], "--allocator", "qp", "--sector", "60", "--json")
    d = json.loads(r.stdout)
    assert r.returncode == 0 and d["allocator"] == "qp 60" and d["recorded_allocator"] == "conventional"
    r = run_cli("replay", res["path"], "--allocator", "explicit", "--sector", "30", "--out",
                tmp_path / "re")
    again = tmp_path / "re" / "P001" / "01-main-conv@explicit30"
    assert r.returncode == 0 and read_trial(again).meta["allocator"] == "explicit 30", r.stderr
    assert run_cli("replay", again, "--check").returncode == 0
    r = run_cli("replay", res["path"], "--allocator", "qp", "--check")
    assert r.returncode == 2 and "recorded allocator" in r.stderr
    r = run_cli("replay", res["path"], "--ship", "A10-10")
    assert r.returncode == 2 and "course-keeping" in r.stderr


def test_dp_logs_are_bit_identical_for_the_same_spec(tmp_path):
    spec = load_protocol(dp_protocol(tmp_path)).trials_for("P001")[1]
    a, b = run_trial(spec, tmp_path / "a"), run_trial(spec, tmp_path / "b")
    assert Path(a["path"], SAMPLES).read_bytes() == Path(b["path"], SAMPLES).read_bytes()


def test_reversals_count_turning_points_beyond_the_swing():
    t = np.arange(0, 100, 0.05)
    assert count_reversals(20 * np.sin(2 * np.pi * t / 10)) == 20      # 10 periods, 20 turns
    assert count_reversals(2 * np.sin(2 * np.pi * t / 10)) == 0        # below the 5 deg swing
    wrapped = (170 + 30 * np.sin(2 * np.pi * t / 25) + 180) % 360 - 180  # crosses +-180
    assert count_reversals(wrapped) == 8


def test_dp_analysis_matches_the_run_it_logged(tmp_path):
    """J (25) and the slew-limit time from the log equal the in-memory closed loop."""
    spec = load_protocol(dp_protocol(tmp_path, weather="calm")).trials_for("P001")[0]
    res = run_trial(spec, tmp_path / "s")
    log = read_trial(res["path"])
    a = analyze_dp_trial(log.frame, spec, log.meta)
    ref = run_dp(make_allocator(spec.allocator, spec.layout), spec.weather, spec.duration_s,
                 spec.dt, spec.seed, spec.target, spec.eta0, spec.vessel)
    late = ref.t >= spec.run_in_s - 1e-9
    J = np.linalg.norm(ref.T_ex[late], axis=1).sum() * spec.dt
    assert a.metrics["thrust_cost"] == pytest.approx(J, rel=1e-9)
    slew = ref.at_slew_limit[late].sum() * spec.dt / 3
    assert a.metrics["slew_limit_s"] == pytest.approx(slew)
    pos = ref.position_error(spec.target)[late]
    assert a.metrics["rms_position_m"] == pytest.approx(np.sqrt(np.mean(pos**2)), rel=1e-12)


def test_analyze_reports_dp_trials_per_allocator(tmp_path):
    study = tmp_path / "s"
    for s in load_protocol(dp_protocol(tmp_path)).trials_for("P001"):
        run_trial(s, study)
    r = run_cli("analyze", study, "--report", tmp_path / "rep")
    assert r.returncode == 0, r.stderr
    assert "allocators compared" in r.stdout and "explicit 60" in r.stdout
    page = (tmp_path / "rep" / "index.html").read_text()
    assert "DP trials (2)" in page and "allocators.png" in page
    assert (tmp_path / "rep" / "P001__01-main-conv" / "thrusters.png").exists()
    with Catalogue(study) as cat:
        df = cat.frame()
    assert set(df.kind) == {"dp"} and set(df.allocator) == {"conventional", "explicit 60"}
    assert df.rms_position_m.notna().all() and df.thrust_cost.gt(0).all()


def test_batch_compares_allocators_over_varied_seeds(tmp_path):
    study = load_protocol(dp_protocol(tmp_path, duration=40.0))
    specs = batch_specs(study, participant_ids(3), vary_seed=True)
    assert len({s.seed for s in specs}) == 6          # per participant, and the trials differ
    results = run_batch(specs, tmp_path / "b", workers=2, progress=False)
    assert all(r["status"] == "complete" for r in results)
    analyses = []
    for r in results:
        log = read_trial(r["path"])
        analyses.append(analyze_dp_trial(log.frame, kinds.spec_from_meta(log.meta), log.meta))
    table = allocator_table(analyses)
    assert list(table.trials) == [3, 3] and table.rms_position_m_sd.gt(0).all()


def test_vary_seed_keeps_trials_that_share_a_seed_paired(tmp_path):
    text = "".join(DP.format(n=n, a=a, extra="", w="moderate", d=30.0)
                   for n, a in (("c", "conventional"), ("q", "qp")))
    study = load_protocol(write_protocol(tmp_path / "p.toml", text, extra="[defaults]\nseed = 5\n"))
    specs = batch_specs(study, participant_ids(3), vary_seed=True)
    seeds = [(s.participant, s.seed) for s in specs]
    per_participant = {p: {s for q, s in seeds if q == p} for p, _ in seeds}
    assert all(len(v) == 1 for v in per_participant.values())        # paired within a participant
    assert len({next(iter(v)) for v in per_participant.values()}) == 3  # new gust per participant


def test_a_running_dp_log_is_readable_before_it_is_finished(tmp_path):
    """Crash safety as for course keeping: the samples synced so far read back."""
    from shiphandling.experiments.kinds.dp.session import DPSession
    from shiphandling.experiments.lifecycle import virtual_operator

    spec = load_protocol(dp_protocol(tmp_path)).trials_for("P001")[0]
    session = DPSession(spec, tmp_path / "t", virtual_operator(spec)).open()
    for _ in range(100):
        session.step()
    session.writer._sync()
    log = read_trial(tmp_path / "t")            # samples.csv.part, writer alive
    assert log.status == "running" and len(log.frame) == 100
    assert tuple(log.frame.columns) == dp_columns(3)
    session.finish("aborted")
    assert read_trial(tmp_path / "t").status == "aborted"


def test_an_older_catalogue_gains_the_dp_columns(tmp_path):
    import sqlite3

    db = sqlite3.connect(tmp_path / "catalogue.sqlite")
    db.execute("CREATE TABLE trials (key TEXT PRIMARY KEY, study TEXT, participant TEXT, "
               "block TEXT, sequence INTEGER, trial TEXT, ship TEXT, sea TEXT, practice INTEGER, "
               "status TEXT, path TEXT, start_utc TEXT, end_utc TEXT, n_samples INTEGER, "
               "rms_heading_deg REAL, rms_rudder_deg REAL, theta_c_deg REAL, crossover_rad_s REAL, "
               "phase_margin_deg REAL, helmsman_lead_deg REAL, coherence_mean REAL, "
               "scores_json TEXT, updated_utc TEXT)")
    db.execute("INSERT INTO trials (key, participant, sequence, status) VALUES ('old', 'P1', 1, 'complete')")
    db.commit()
    db.close()
    spec = load_protocol(dp_protocol(tmp_path)).trials_for("P001")[0]
    run_trial(spec, tmp_path)
    with Catalogue(tmp_path) as cat:
        df = cat.frame()
    assert set(df.key) == {"old", spec.key}
    assert df.set_index("key").at[spec.key, "allocator"] == "conventional"


def test_weather_and_layout_files_resolve_relative_to_the_protocol(tmp_path):
    sub = tmp_path / "study"
    sub.mkdir()
    w = '[[weather]]\nname = "{n}"\nwind_mps = {u}\nwind_from_deg = 0.0\ncurrent_mps = 0.0\ncurrent_to_deg = 0.0\n'
    (sub / "w.toml").write_text(w.format(n="gale", u=20.0) + w.format(n="breeze", u=5.0))
    shutil.copy(LAYOUT_FILES["dp60"], sub / "l.toml")
    trial = DP.format(n="x", a="qp", extra='layout = "l.toml"\n', w="w.toml#breeze", d=30.0)
    spec = load_protocol(write_protocol(sub / "p.toml", trial)).trials_for("P1")[0]
    assert spec.weather.name == "breeze" and spec.weather.wind_mps == 5.0
    assert spec.layout == load_dp_layout("dp60")
