"""Trials end to end: determinism, replay --check, resume after kill -9, catalogue,
batch locally and on a Dask LocalCluster."""
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT, run_cli, write_protocol

from shiphandling.experiments.batch import batch_specs, participant_ids, run_batch
from shiphandling.experiments.catalogue import Catalogue
from shiphandling.experiments.kinds.course.session import CourseSession as TrialSession
from shiphandling.experiments.trial_run import run_trial
from shiphandling.experiments.protocol import load_protocol
from shiphandling.experiments.trial_log import SAMPLES, read_trial

SHORT = ('[[block.trial]]\nname = "{n}"\nship = "{s}"\nsea = "heavy"\nduration_s = {d}\n'
         'run_in_s = 10.0\n')


def protocol(tmp_path, trials=(("a", "A10-10"), ("b", "E10-10")), duration=120.0):
    return write_protocol(tmp_path / "p.toml",
                          "".join(SHORT.format(n=n, s=s, d=duration) for n, s in trials))


def test_same_spec_gives_bit_identical_logs(tmp_path):
    spec = load_protocol(protocol(tmp_path)).trials_for("P001")[0]
    a = run_trial(spec, tmp_path / "s1")
    b = run_trial(spec, tmp_path / "s2")
    assert Path(a["path"], SAMPLES).read_bytes() == Path(b["path"], SAMPLES).read_bytes()


def test_a_scripted_helm_drives_the_same_session(tmp_path):
    """The interface a human helm uses: an object with command(obs)."""
    class Scripted:
        raw = 0.0
        def command(self, obs):
            self.raw = 0.25
            return 0.01 * np.sign(obs.error)
    spec = load_protocol(protocol(tmp_path)).trials_for("P001")[0]
    s = TrialSession(spec, tmp_path / "t", Scripted(), {"kind": "scripted"}).open()
    for _ in range(100):
        s.step(wall_s=0.0)
    s.finish("aborted")
    log = read_trial(tmp_path / "t")
    assert log.status == "aborted" and len(log.frame) == 100
    assert set(np.abs(log.frame["helm_cmd_rad"].round(12))) <= {0.0, 0.01}
    assert (log.frame["device_raw"] == 0.25).all()


def test_replay_check_passes_fresh_and_fails_tampered(tmp_path):
    p = run_cli("simulate", "--ship", "A10-10", "--sea", "heavy", "--duration", 200,
                "--seed", 4, "--out", tmp_path / "s", "--json")
    assert p.returncode == 0, p.stderr
    folder = json.loads(p.stdout)[0]["path"]
    ok = run_cli("replay", folder, "--check")
    assert ok.returncode == 0 and "max |replayed - recorded heading| = 0 deg" in ok.stdout
    csv = Path(folder, SAMPLES)
    lines = csv.read_text().split("\n")
    fields = lines[1500].split(",")
    fields[12] = repr(float(fields[12]) + 1e-4)       # helm_cmd_rad of one sample
    lines[1500] = ",".join(fields)
    csv.write_text("\n".join(lines))
    bad = run_cli("replay", folder, "--check", "--json")
    assert bad.returncode == 1
    assert json.loads(bad.stdout)["max_abs_diff_deg"] > 1e-9
    other = run_cli("replay", folder, "--ship", "A10-4", "--json")
    assert other.returncode == 0 and json.loads(other.stdout)["ship"] == "A10-4"


def test_replay_of_a_hand_edited_log_names_the_row(tmp_path):
    spec = load_protocol(protocol(tmp_path)).trials_for("P001")[0]
    r = run_trial(spec, tmp_path / "s")
    csv = Path(r["path"], SAMPLES)
    lines = csv.read_text().split("\n")
    lines[10] = lines[10].replace(",", ";", 3)
    csv.write_text("\n".join(lines))
    p = run_cli("replay", r["path"])
    assert p.returncode == 2 and "line 11" in p.stderr and "Traceback" not in p.stderr


def protocol_one_by_one(tmp_path, trials, duration):
    """A protocol whose helmsman has no batched form (an autopilot with weather adjust),
    so simulate runs its trials one after another."""
    return write_protocol(tmp_path / "p.toml",
                          "".join(SHORT.format(n=n, s=s, d=duration) for n, s in trials),
                          extra='[virtual]\nkind = "autopilot"\nweather_adjust = "deadband"\n')


def _wait_for(predicate, timeout_s=60.0):
    deadline = time.monotonic() + timeout_s
    while not predicate() and time.monotonic() < deadline:
        time.sleep(0.02)
    assert predicate(), "timed out"


def _check_attempts(out, killed: list[str], n_trials: int = 3):
    """The catalogue after resuming: every trial complete, the killed attempts kept and
    indexed as attempt 1."""
    with Catalogue(out) as cat:
        df = cat.frame()
    current = df[df.attempt == 0]
    assert list(current["status"]) == ["complete"] * n_trials
    attempts = df[df.attempt > 0]
    assert sorted(attempts.trial_key) == sorted(f"P001/{k}" for k in killed)
    assert set(attempts.status) == {"incomplete"}
    assert all((out / p).exists() for p in df["path"])


def test_kill_9_during_simulate_then_resume(tmp_path):
    """One by one: the trial being written when simulate is killed is incomplete, the
    finished one is kept, and the rerun moves the killed attempt aside."""
    trials = (("a", "A10-10"), ("b", "A10-20"), ("c", "E10-10"))
    f = protocol_one_by_one(tmp_path, trials, duration=3600.0)
    out = tmp_path / "s"
    proc = subprocess.Popen([sys.executable, "main.py", "simulate", "--protocol", str(f),
                             "--participant", "P001", "--out", str(out)], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    first = out / "P001" / "01-main-a" / SAMPLES
    _wait_for(first.exists)
    time.sleep(0.3)                                  # into the second trial
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    assert first.exists()
    second = out / "P001" / "02-main-b"
    assert read_trial(second).status == "incomplete"
    p = run_cli("simulate", "--protocol", f, "--participant", "P001", "--out", out, "--json")
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    assert [r["skipped"] for r in res] == [True, False, False]
    assert res[1]["moved_aside"].endswith("02-main-b.incomplete-1")
    assert read_trial(res[1]["moved_aside"]).status == "incomplete"   # kept, not lost
    _check_attempts(out, ["02-main-b"])
    listed = run_cli("trials", "list", out, "--json")
    assert [(r["trial"], r["attempt"]) for r in json.loads(listed.stdout)] == [
        ("a", 0), ("b", 0), ("b", 1), ("c", 0)]


def test_kill_9_during_a_grouped_simulate_then_resume(tmp_path):
    """Trials stepped together (experiments.grouped): killed while the group runs, every
    trial of it reads incomplete (sidecar running, no live lock), nothing is lost, and
    the rerun gives the logs an uninterrupted run gives, byte for byte."""
    trials = (("a", "A10-10"), ("b", "A10-20"), ("c", "E10-10"))
    f = protocol(tmp_path, trials=trials, duration=3600.0)
    out = tmp_path / "s"
    proc = subprocess.Popen([sys.executable, "main.py", "simulate", "--protocol", str(f),
                             "--participant", "P001", "--out", str(out)], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    folders = [out / "P001" / f"0{i + 1}-main-{n}" for i, (n, _) in enumerate(trials)]
    _wait_for(lambda: all((d / "trial.json").exists() for d in folders))
    time.sleep(0.3)                                  # stepping: 3 x 72,000 steps
    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    assert [read_trial(d).status for d in folders] == ["incomplete"] * 3
    assert not any((d / SAMPLES).exists() for d in folders)
    p = run_cli("simulate", "--protocol", f, "--participant", "P001", "--out", out, "--json")
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    assert [r["skipped"] for r in res] == [False] * 3
    assert [Path(r["moved_aside"]).name for r in res] == [
        f"{d.name}.incomplete-1" for d in folders]
    _check_attempts(out, [d.name for d in folders])
    clean = tmp_path / "clean"
    assert run_cli("simulate", "--protocol", f, "--participant", "P001", "--out",
                   clean).returncode == 0
    for d in folders:
        assert (d / SAMPLES).read_bytes() == (clean / "P001" / d.name / SAMPLES).read_bytes()


WRITER = r"""
import sys
from pathlib import Path
from dataclasses import replace
from shiphandling.experiments.adhoc import single_trial_spec
from shiphandling.experiments.catalogue import Catalogue
from shiphandling.experiments.trial_log import FORMAT_VERSION, write_json_atomic
study, tag = Path(sys.argv[1]), sys.argv[2]
base = single_trial_spec("A10-10", "calm", 10.0)
with Catalogue(study) as cat:
    for i in range(60):
        d = study / tag / f"{i:03d}"
        d.mkdir(parents=True)
        spec = replace(base, participant=tag, sequence=i + 1, trial=str(i))
        meta = {"key": f"{tag}/{i:03d}", "status": "complete", "n_samples": i,
                "format_version": FORMAT_VERSION, "spec": spec.to_dict()}
        write_json_atomic(d / "trial.json", meta)
        cat.record(d, meta)
"""


def test_two_processes_writing_one_catalogue(tmp_path):
    procs = [subprocess.Popen([sys.executable, "-c", WRITER, str(tmp_path), tag], cwd=ROOT)
             for tag in ("A", "B")]
    assert [p.wait(120) for p in procs] == [0, 0]
    with Catalogue(tmp_path) as cat:
        df = cat.frame()
        assert cat.integrity_ok()
    assert len(df) == 120 and df["key"].is_unique
    assert sorted(df.groupby("participant").size()) == [60, 60]


def test_batch_local_processes_and_dask_cluster_agree(tmp_path):
    """Course-keeping and DP trials alike."""
    dask = pytest.importorskip("dask.distributed")
    path = protocol(tmp_path)
    path.write_text(path.read_text() + '[[block.trial]]\nname = "dp"\nkind = "dp"\n'
                    'allocator = "explicit"\nsector_deg = 60.0\nweather = "moderate"\n'
                    'duration_s = 120.0\nrun_in_s = 10.0\n')
    study = load_protocol(path)
    specs = batch_specs(study, participant_ids(3), vary_seed=True)
    assert sorted({s.kind for s in specs}) == ["course", "dp"]
    local = run_batch(specs, tmp_path / "local", workers=2, progress=False)
    assert sorted(r["status"] for r in local) == ["complete"] * 9
    with dask.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None) as cluster:
        assert len(cluster.workers) == 2
        remote = run_batch(specs, tmp_path / "dask", scheduler=cluster.scheduler_address,
                           progress=False)
    assert sorted(r["status"] for r in remote) == ["complete"] * 9
    for s in specs:
        a = (tmp_path / "local" / s.key / SAMPLES).read_bytes()
        b = (tmp_path / "dask" / s.key / SAMPLES).read_bytes()
        assert a == b
    with Catalogue(tmp_path / "dask") as cat:
        assert len(cat.frame()) == 9
    again = run_batch(specs, tmp_path / "local", workers=2, progress=False)
    assert all(r["skipped"] for r in again)


def test_batch_cli_reports_and_a_bad_trial_does_not_stop_others(tmp_path):
    f = protocol(tmp_path)
    p = run_cli("batch", "--protocol", f, "--participants", 2, "--out", tmp_path / "s",
                "--workers", 2)
    assert p.returncode == 0, p.stderr
    assert "4 trials" in p.stdout
    assert "4/4" not in p.stderr                 # no bar when stderr is not a terminal
    bad = run_cli("batch", "--protocol", f, "--participants", 0, "--out", tmp_path / "s")
    assert bad.returncode == 2 and "participants" in bad.stderr


def test_main_job_runs_headless(tmp_path):
    p = run_cli("run", "--headless", "--participants", "1", "--out", tmp_path / "d")
    assert p.returncode == 0, p.stderr
    assert "1 virtual helmsman" in p.stdout
    logs = sorted((tmp_path / "d").rglob(SAMPLES))
    assert len(logs) == 5 and all(read_trial(f.parent).status == "complete" for f in logs)
    # --json (issue 18): one document with the trials (now skipped: complete) and analyses
    j = run_cli("run", "--headless", "--participants", "1", "--out", tmp_path / "d", "--json")
    assert j.returncode == 0, j.stderr
    d = json.loads(j.stdout)                         # nothing else on stdout
    assert len(d["trials"]) == len(d["analyses"]) == 5 and all(t["skipped"] for t in d["trials"])
    assert d["report"].endswith("index.html")
    assert all(a["rms_heading_deg"] > 0 for a in d["analyses"])


def test_rms_heading_error_and_rms_heading_angle_are_named_apart(tmp_path):
    """The station and analyze said "rms heading" for the heading error and replay for the
    heading angle (six times apart after a course change)."""
    spec_args = ["--ship", "A10-10", "--sea", "heavy", "--duration", "60", "--seed", "2"]
    p = run_cli("simulate", *spec_args, "--out", tmp_path / "s")
    assert p.returncode == 0, p.stderr
    folder = next((tmp_path / "s").rglob(SAMPLES)).parent
    r = run_cli("replay", folder, "--json")
    d = json.loads(r.stdout)
    log = read_trial(folder)
    angle = float(np.sqrt(np.mean(log.frame.heading_deg.to_numpy() ** 2)))
    assert d["rms_heading_angle_deg"] == pytest.approx(angle, rel=1e-9)
    assert "rms heading angle" in run_cli("replay", folder).stdout
    a = run_cli("analyze", folder)
    assert "rms heading error" in a.stdout and "rms heading angle" not in a.stdout
