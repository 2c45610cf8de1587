"""Virtual trials stepped together on the batched core (experiments.grouped): the same
bytes as each trial run alone, for every helmsman family and mixed groups; the whole-
array CSV writer against the row writer; the life cycle's rules (busy, changed spec,
interruption) in a group; scores without logs against ``analyze``; one BLAS thread."""
import json
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from helpers import run_cli, write_protocol

from shiphandling.experiments import kinds
from shiphandling.experiments.batch import batch_specs, one_blas_thread, participant_ids, run_batch
from shiphandling.experiments.grouped import plan, run_specs, score_specs
from shiphandling.experiments.lifecycle import SpecChanged
from shiphandling.experiments.trial_run import run_trial
from shiphandling.experiments.locks import TrialLock
from shiphandling.experiments.protocol import load_protocol
from shiphandling.experiments.trial_log import (
    SAMPLES,
    SIDECAR,
    _fmt,
    float_strings,
    format_block,
    read_trial,
)

TRIALS = """
[[block.trial]]
name = "a"
ship = "E10-10"
[[block.trial]]
name = "b"
ship = "A10-4"
course_deg = 10.0
[[block.trial]]
name = "c"
ship = "D25-5"
disturbance = "multisine"
[[block.trial]]
name = "d"
ship = "A40-4"
sea = "calm"
"""
DEFAULTS = '[defaults]\nsea = "heavy"\nduration_s = 60.0\nrun_in_s = 10.0\n'

HELMSMEN = {
    "pd-remnant": {"kind": "pd", "remnant_rms_deg": 0.5, "tau": 0.3},
    "pd": {"kind": "pd"},
    "autopilot": {"kind": "autopilot"},
    "mcruer-remnant": {"kind": "mcruer", "remnant_rms_deg": 0.3},
    "mcruer-no-delay": {"kind": "mcruer", "tau": 0.0},
    "human-linear": {"kind": "human", "style": "linear"},
    "human-bangbang": {"kind": "human", "style": "bangbang", "remnant_rms_deg": 0.0},
    "human-deadzone": {"kind": "human", "style": "bangbang_deadzone"},
}
_VOLATILE = ("start_utc", "end_utc", "pid", "host", "pid_start", "boot_id")


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    return load_protocol(write_protocol(tmp_path_factory.mktemp("p") / "p.toml", TRIALS,
                                        extra=DEFAULTS))


def _same_logs(a: Path, b: Path, specs) -> None:
    for s in specs:
        fa, fb = a / s.key, b / s.key
        assert (fa / SAMPLES).read_bytes() == (fb / SAMPLES).read_bytes(), s.key
        ma, mb = (json.loads((f / SIDECAR).read_text()) for f in (fa, fb))
        envs = []
        for m in (ma, mb):
            for k in _VOLATILE:
                m.pop(k)
            env = m.pop("environment")    # a worker runs BLAS on one thread: say so, but
            for lib in env["blas"]:       # the libraries and versions are the same
                lib.pop("num_threads")
            envs.append(env)
        assert ma == mb, s.key
        assert envs[0] == envs[1], s.key


@pytest.mark.parametrize("name", list(HELMSMEN))
def test_a_group_writes_the_bytes_each_trial_writes_alone(tmp_path, study, name):
    specs = batch_specs(study, participant_ids(2), HELMSMEN[name])
    assert plan(specs) == [list(range(len(specs)))]            # one group: same dt, length
    for s in specs:
        run_trial(s, tmp_path / "alone")
    res = run_specs(specs, tmp_path / "together")
    assert [r["status"] for r in res] == ["complete"] * len(specs)
    assert [r["n_samples"] for r in res] == [s.n_steps for s in specs]
    _same_logs(tmp_path / "alone", tmp_path / "together", specs)


def test_remnants_past_their_first_chunk_of_normals(tmp_path):
    """4,400 steps: the remnants draw their second chunk of 4,096 normals as alone."""
    long = load_protocol(write_protocol(tmp_path / "p.toml", TRIALS.split("[[block.trial]]")[0]
                                        + "[[block.trial]]" + TRIALS.split("[[block.trial]]")[1],
                                        extra=DEFAULTS.replace("60.0", "220.0")))
    specs = []
    for n, name in enumerate(("pd-remnant", "mcruer-remnant", "human-linear")):
        specs += batch_specs(long, [f"P{n + 1:03d}"], HELMSMEN[name])
    assert {s.n_steps for s in specs} == {4400}
    for s in specs:
        run_trial(s, tmp_path / "alone")
    run_specs(specs, tmp_path / "together")
    _same_logs(tmp_path / "alone", tmp_path / "together", specs)


def test_a_mixed_group_of_every_family_writes_the_same_bytes(tmp_path, study):
    specs = []
    for n, table in enumerate(HELMSMEN.values()):
        specs += batch_specs(study, [f"P{n + 1:03d}"], table)[:1]      # trial a each
    assert plan(specs) == [list(range(len(specs)))]
    for s in specs:
        run_trial(s, tmp_path / "alone")
    run_specs(specs, tmp_path / "together")
    _same_logs(tmp_path / "alone", tmp_path / "together", specs)
    assert run_cli("replay", tmp_path / "together" / specs[0].key, "--check").returncode == 0


def test_helmsmen_without_a_batched_form_run_alone(tmp_path, study):
    specs = batch_specs(study, participant_ids(2),
                        {"kind": "autopilot", "weather_adjust": "deadband"})
    assert all(len(r) == 1 for r in plan(specs))
    assert all(r["status"] == "complete" for r in run_specs(specs, tmp_path / "s"))


def test_the_block_writer_writes_what_the_row_writer_writes():
    rng = np.random.default_rng(4)
    n = 200_000
    x = rng.normal(0, 1, n) * 10.0 ** rng.integers(-12, 20, n)
    x[:2000] = np.round(x[:2000])
    x[2000:4000] = np.arange(2000) * 0.05
    edges = [0.0, -0.0, math.nan, math.inf, -math.inf, 1e-4, -1e-4, np.nextafter(1e-4, 0),
             1e9, np.nextafter(1e9, 0), 5e-324, 1.7976931348623157e308, 1e16, 123456789.5]
    x = np.concatenate([x, edges])
    assert float_strings(x).to_pylist() == [repr(v) for v in x.tolist()]
    cols = [x[:1000], x[1000:2000] * 3, "nan", "", x[2000:3000]]
    text, rows = format_block(cols)
    by_row = "".join(",".join(_fmt(c if isinstance(c, str) else c[k]) for c in cols) + "\n"
                     for k in range(1000))
    assert rows == 1000 and text == by_row


def test_a_trial_another_process_writes_is_left_alone_and_the_group_goes_on(tmp_path, study):
    specs = [s for s in batch_specs(study, participant_ids(3)) if s.trial == "a"]
    out = tmp_path / "s"
    with TrialLock(out / specs[1].key):
        res = run_specs(specs, out)
    assert [r["status"] for r in res] == ["complete", "busy", "complete"]
    assert not (out / specs[1].key / SIDECAR).exists()


def test_a_changed_spec_stops_the_group_where_one_by_one_would(tmp_path, study):
    """simulate: the trials before the changed one run, then it raises; batch: the
    changed trial fails and the others run."""
    from dataclasses import replace

    specs = [s for s in batch_specs(study, participant_ids(3)) if s.trial == "a"]
    out = tmp_path / "s"
    run_specs(specs[1:2], out)
    changed = [specs[0], replace(specs[1], seed=specs[1].seed + 1), specs[2]]
    with pytest.raises(SpecChanged, match="another trial spec"):
        run_specs(changed, out)
    assert read_trial(out / specs[0].key).status == "complete"
    assert not (out / specs[2].key).exists()
    res = run_specs(changed, out, stop_on_change=False)
    assert [r["status"] for r in res] == ["complete", "failed", "complete"]
    assert res[0]["skipped"] and "another trial spec" in res[1]["error"]
    # a failed row is keyed as the catalogue keys the trial (it was participant/trial)
    assert [r["key"] for r in res] == [s.key for s in changed]


def test_a_trial_that_cannot_run_in_a_batch_worker_is_reported_under_its_catalogue_key(study):
    from shiphandling.experiments.batch import _failed

    spec = batch_specs(study, participant_ids(2))[3]
    assert _failed(spec.to_dict(), "boom") == {"key": spec.key, "status": "failed",
                                              "error": "boom"}
    assert _failed({"trial": "x"}, "boom")["key"] == "?/x"      # what a broken dict allows


def test_an_interrupted_group_leaves_its_trials_unfinished_and_a_rerun_finishes_them(
        tmp_path, study, monkeypatch):
    specs = [s for s in batch_specs(study, participant_ids(3)) if s.trial == "a"]
    out = tmp_path / "s"
    kind = kinds.kind_of(specs[0])

    def interrupted(sessions):
        raise KeyboardInterrupt

    monkeypatch.setattr(type(kind), "run_together", lambda self, sessions: interrupted(sessions))
    with pytest.raises(KeyboardInterrupt):
        run_specs(specs, out)
    assert [read_trial(out / s.key).status for s in specs] == ["aborted"] * 3
    monkeypatch.undo()
    res = run_specs(specs, out)
    assert all(r["status"] == "complete" and r["moved_aside"] for r in res)
    assert all(read_trial(r["moved_aside"]).status == "aborted" for r in res)   # kept


def test_scores_without_logs_equal_the_scores_analyze_gives(tmp_path, study):
    specs = batch_specs(study, participant_ids(2), HELMSMEN["mcruer-remnant"])
    rows = score_specs(specs)
    out = tmp_path / "s"
    run_specs(specs, out)
    r = run_cli("analyze", out, "--json")
    assert r.returncode == 0, r.stderr
    analysed = {d["key"]: d for d in json.loads(r.stdout)}
    assert len(analysed) == len(rows) == len(specs)
    for row in rows:
        a = analysed[next(k for k in analysed if k.endswith(row["key"]))]["scores"]
        for f in ("rms_heading_deg", "rms_rudder_deg", "rms_helm_deg", "rms_yaw_rate_degps"):
            assert row[f] == pytest.approx(a[f], rel=1e-9, abs=1e-12), (row["key"], f)
        for f in ("time_outside_tolerance_s", "fraction_outside_tolerance", "analysed_s"):
            assert row[f] == pytest.approx(a[f], rel=1e-12), (row["key"], f)


def test_the_scores_only_command_line(tmp_path, study):
    proto = Path(study.path)
    out = tmp_path / "s"
    r = run_cli("batch", "--protocol", proto, "--participants", "3", "--out", out,
                "--scores-only", "--workers", "2", "--json")
    assert r.returncode == 0, r.stderr
    rows = json.loads(r.stdout)
    assert len(rows) == 12 and not any(out.glob("P00*"))        # no trial folders
    table = (out / "scores.csv").read_text().splitlines()
    assert len(table) == 13 and table[0].startswith("key,participant,block")
    again = run_cli("simulate", "--protocol", proto, "--participant", "P002", "--out", out,
                    "--scores-only")
    assert again.returncode == 0, again.stderr
    assert "scores.previous-1.csv" in again.stdout and (out / "scores.previous-1.csv").exists()
    p2 = [row for row in rows if row["participant"] == "P002"]
    lines = (out / "scores.csv").read_text().splitlines()
    assert len(lines) == 5 and all(row["key"] in "".join(lines) for row in p2)
    bad = run_cli("batch", "--protocol", proto, "--participants", "1", "--out", out,
                  "--scores-only", "--operator", "autopilot")
    assert bad.returncode == 0                          # a plain autopilot has a batched form
    wa = write_protocol(tmp_path / "wa.toml", TRIALS, extra=DEFAULTS + '[virtual]\nkind = '
                        '"autopilot"\nweather_adjust = "backlash"\n')
    refused = run_cli("batch", "--protocol", wa, "--participants", "1", "--out", out,
                      "--scores-only")
    assert refused.returncode == 2 and "no batched form" in refused.stderr
    assert "Traceback" not in refused.stderr
    for args in (["--group-size", "0"], ["--group-size", "x"]):
        r = run_cli("batch", "--protocol", proto, "--participants", "1", "--out", out, *args)
        assert r.returncode == 2 and "--group-size" in r.stderr and "Traceback" not in r.stderr


def test_batch_group_sizes_and_workers_give_the_same_logs(tmp_path, study):
    specs = batch_specs(study, participant_ids(3), HELMSMEN["pd-remnant"])
    run_batch(specs, tmp_path / "one", group_size=1, progress=False)
    run_batch(specs, tmp_path / "two", workers=2, progress=False)
    _same_logs(tmp_path / "one", tmp_path / "two", specs)
    shutil.rmtree(tmp_path / "one")


def test_workers_use_one_blas_thread():
    from threadpoolctl import threadpool_info

    with one_blas_thread():
        pools = threadpool_info()
    assert pools and all(p["num_threads"] == 1 for p in pools)


def test_groups_of_long_trials_are_bounded_in_memory(tmp_path):
    """A logged group holds at most LOG_STEP_BUDGET trial-steps until it is written:
    2-hour trials (144,000 steps) go 10 at a time, ten-minute ones 128; scores-only
    groups keep no histories and are not bounded so."""
    from shiphandling.experiments.group_size import GROUP_SIZE, LOG_STEP_BUDGET

    long = load_protocol(write_protocol(tmp_path / "p.toml", TRIALS.split("[[block.trial]]")[0]
                                        + "[[block.trial]]" + TRIALS.split("[[block.trial]]")[1],
                                        extra=DEFAULTS.replace("60.0", "7200.0")))
    specs = batch_specs(long, participant_ids(25))
    runs = plan(specs)
    assert sorted(i for r in runs for i in r) == list(range(25))
    assert max(len(r) for r in runs) * specs[0].n_steps <= LOG_STEP_BUDGET
    assert max(len(r) for r in runs) == 9 and len(runs) == 3
    assert plan(specs, step_budget=None) == [list(range(25))]
    assert LOG_STEP_BUDGET // 12_000 == GROUP_SIZE


def test_an_out_that_cannot_be_a_study_folder_is_named(tmp_path, study):
    (tmp_path / "file").write_text("x")
    for out, why in ((tmp_path / "file", "is a file"), (tmp_path / "file" / "s", "not a directory")):
        for extra in ([], ["--scores-only"]):
            r = run_cli("batch", "--protocol", Path(study.path), "--participants", "1", "--out",
                        out, *extra)
            assert r.returncode == 2 and "cannot be the study folder" in r.stderr, r.stderr
            assert why in r.stderr and "Traceback" not in r.stderr
