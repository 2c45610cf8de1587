"""A study folder that cannot lie (issue: trial identity and locking, resume by spec,
a catalogue that is an index of the logs, one bad trial never stops a study). Each
test replays a symptom found by using the program as a careful researcher would."""
import json
import os
import random
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
from helpers import ROOT, ctrl_c_as_in_a_terminal, run_cli, wait_until, write_protocol

from shiphandling.experiments.catalogue import CATALOGUE_FILE, Catalogue
from shiphandling.experiments.trial_run import run_trial
from shiphandling.experiments.protocol import load_protocol
from shiphandling.experiments.trial_log import PART, SAMPLES, SIDECAR, read_trial

TRIAL = ('[[block.trial]]\nname = "{n}"\nship = "{s}"\nsea = "heavy"\nduration_s = {d}\n'
         'run_in_s = 10.0\n')


def protocol(tmp_path, names=("a", "b"), ships=("A10-10", "E10-10"), duration=120.0,
             extra="", name="p.toml"):
    body = "".join(TRIAL.format(n=n, s=s, d=duration) for n, s in zip(names, ships))
    return write_protocol(tmp_path / name, body, extra)


def current_trials(study: Path) -> list[Path]:
    return sorted(p.parent for p in study.rglob(SIDECAR)
                  if ".incomplete-" not in p.parent.name and ".superseded-" not in p.parent.name)


def assert_study_is_consistent(study: Path) -> None:
    """Every complete trial replays exactly, no trial has two current folders, and the
    catalogue's rows are exactly the trial folders on disk with their statuses."""
    folders = sorted(p.parent for p in study.rglob(SIDECAR))
    for f in folders:
        log = read_trial(f)
        if log.status == "complete":
            assert not log.problems, log.problems
            r = run_cli("replay", f, "--check")
            assert r.returncode == 0, (f, r.stdout, r.stderr)
    keys = [str(f.relative_to(study)) for f in folders]
    assert len(keys) == len(set(keys))
    with Catalogue(study) as cat:
        df = cat.frame()
    assert sorted(df.key) == sorted(keys)
    for f in folders:
        row = df.set_index("key").loc[str(f.relative_to(study))]
        assert row.status == read_trial(f).status


# ------------------------------------------------------------------ concurrency
@pytest.mark.parametrize("second", [[], ["--operator", "pd"], ["--participants", "2"]],
                         ids=["same", "other-operator", "other-participants"])
def test_two_concurrent_batches_on_one_study(tmp_path, second):
    proto = protocol(tmp_path, duration=240.0)
    study = tmp_path / "s"
    base = [sys.executable, "main.py", "batch", "--protocol", str(proto), "--out", str(study),
            "--workers", "2", "--json"]
    a = subprocess.Popen(base + ["--participants", "3"], cwd=ROOT, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    b_args = base + (second if "--participants" in second else ["--participants", "3"] + second)
    b = subprocess.Popen(b_args, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    out_a, err_a = a.communicate(240)
    out_b, err_b = b.communicate(240)
    assert "Traceback" not in err_a + err_b
    results = json.loads(out_a) + json.loads(out_b)
    assert {r["status"] for r in results} <= {"complete", "busy", "failed"}
    for r in results:
        if r["status"] == "failed":      # only the spec conflict of another operator
            assert "another trial spec" in r["error"] and second == ["--operator", "pd"]
    assert_study_is_consistent(study)
    assert len(current_trials(study)) == 6
    assert all(read_trial(f).status == "complete" for f in current_trials(study))


def test_a_trial_another_process_writes_is_left_alone(tmp_path):
    spec = load_protocol(protocol(tmp_path)).trials_for("P001")[0]
    study = tmp_path / "s"
    folder = study / spec.key
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time; from shiphandling.experiments.locks import TrialLock; "
        f"TrialLock({str(folder)!r}).acquire(); print('locked', flush=True); time.sleep(60)")],
        cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        folder.mkdir(parents=True)
        (folder / "marker").write_text("a live writer's folder")
        r = run_trial(spec, study)
        assert r["status"] == "busy" and f"PID {holder.pid}" in r["error"]
        assert (folder / "marker").exists() and not list(folder.parent.glob("*.incomplete-*"))
    finally:
        holder.kill()
        holder.wait()
    r = run_trial(spec, study)          # the holder is dead: its lock went with it
    assert r["status"] == "complete" and r["moved_aside"].endswith(".incomplete-1")


def test_kill_9_of_batch_leaves_no_worker_running(tmp_path):
    psutil = pytest.importorskip("psutil")
    proto = protocol(tmp_path, duration=3600.0)
    study = tmp_path / "s"
    p = subprocess.Popen([sys.executable, "main.py", "batch", "--protocol", str(proto),
                          "--participants", "4", "--workers", "2", "--out", str(study)],
                         cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wait_until(lambda: len(list(study.rglob(SIDECAR))) >= 2, 300,
               "two trials open (sidecars written)")
    workers = psutil.Process(p.pid).children(recursive=True)
    assert len(workers) >= 2
    p.send_signal(signal.SIGKILL)
    p.wait(30)
    gone, alive = psutil.wait_procs(workers, timeout=60)
    assert not alive, [w.pid for w in alive]
    listed = json.loads(run_cli("trials", "list", study, "--json").stdout)
    assert listed and {d["status"] for d in listed} <= {"incomplete", "complete"}


ORPHAN_SCRIPT = """
import multiprocessing, os, sys, time
from concurrent.futures import ProcessPoolExecutor
sys.path.insert(0, {root!r})
from shiphandling.experiments.workers import init_worker

def slow_start(started):
    with open(started, "w") as fh:
        fh.write(str(os.getpid()))
    time.sleep(1.5)                # still importing when the parent is killed
    init_worker()

if __name__ == "__main__":
    pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context(sys.argv[2]),
                               initializer=slow_start, initargs=(sys.argv[1],))
    pool.submit(time.sleep, 60)
    time.sleep(60)
"""


@pytest.mark.parametrize("start", ["spawn", "fork"])
def test_a_worker_whose_parent_died_while_it_started_ends(tmp_path, start):
    """A kill -9 of batch while a worker was still starting left that worker waiting for
    work forever (found with grouped runs: one worker opened two trials before the
    other had started): the death signal is asked for after the parent is gone, and the
    watchdog took init for the parent."""
    psutil = pytest.importorskip("psutil")
    script, started = tmp_path / "orphan.py", tmp_path / "started"
    script.write_text(ORPHAN_SCRIPT.format(root=str(ROOT)))
    p = subprocess.Popen([sys.executable, str(script), str(started), start], cwd=tmp_path)
    wait_until(lambda: started.exists() and started.read_text(), 300, "the worker to start",
               poll_s=0.02)
    worker = psutil.Process(int(started.read_text()))
    p.send_signal(signal.SIGKILL)
    p.wait(30)
    gone, alive = psutil.wait_procs([worker], timeout=1.5 + 60)
    for w in alive:
        w.kill()
    assert not alive, "the worker outlived its parent"


# --------------------------------------------------------------- kills, resume
def _ran_for_cpu(p: subprocess.Popen, cpu_s: float, timeout_s: float = 300.0) -> bool:
    """Wait until ``p`` has used ``cpu_s`` s of CPU (True) or has ended (False)."""
    psutil = pytest.importorskip("psutil")
    deadline = time.monotonic() + timeout_s
    while p.poll() is None and time.monotonic() < deadline:
        try:
            t = psutil.Process(p.pid).cpu_times()
        except psutil.Error:
            return False
        if t.user + t.system >= cpu_s:
            return p.poll() is None
        time.sleep(0.01)
    return p.poll() is None


@pytest.mark.slow
def test_kill_9_loop_then_resume_matches_an_uninterrupted_run(tmp_path):
    # ten trials, five groups. Each run is killed at 9-27 % of the CPU time a whole run
    # takes on this machine (measured on the reference run, imports included), so that
    # killed runs leave work for the next often enough for three kills. At a fixed
    # 0.7-2.2 s (about that share of 8 s), a machine that ran the study in 3 s of CPU
    # finished it after two kills.
    import resource
    names = tuple("abcdefghij")
    proto = protocol(tmp_path, names=names, ships=("A10-10", "E10-10") * 5, duration=600.0)
    ref, study = tmp_path / "ref", tmp_path / "s"

    def command(out):
        return [sys.executable, "main.py", "simulate", "--protocol", str(proto),
                "--participant", "P1", "--out", str(out), "--group-size", "2"]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    assert subprocess.run(command(ref), cwd=ROOT, capture_output=True).returncode == 0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    run_cpu_s = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    rng = random.Random(5)
    cmd = command(study)                                  # groups of two: kills land in all phases
    kills = 0
    for _ in range(12):     # a fixed number of runs: once the study is complete a run is
        p = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL,   # quick and seldom killed
                             stderr=subprocess.DEVNULL)
        # the moment of the kill in the child's own CPU time, not in wall time: on a busy
        # machine a wall-clock moment lands before the child has even imported its code
        if _ran_for_cpu(p, rng.uniform(0.09, 0.27) * run_cpu_s):
            p.send_signal(signal.SIGKILL)
            kills += 1
        p.wait(120)
    assert kills >= 3 and list(study.glob("P1/*.incomplete-*")), (kills, run_cpu_s)  # mid-trial
    final = run_cli("simulate", "--protocol", proto, "--participant", "P1", "--out", study)
    assert final.returncode == 0, final.stderr
    for f in current_trials(ref):
        twin = study / f.relative_to(ref)
        assert (twin / SAMPLES).read_bytes() == (f / SAMPLES).read_bytes()
    assert len(current_trials(study)) == len(names)
    assert_study_is_consistent(study)
    before = Catalogue(study).frame().set_index("key")[["status", "attempt", "trial_key"]]
    (study / CATALOGUE_FILE).unlink()
    assert run_cli("trials", "reindex", study).returncode == 0
    after = Catalogue(study).frame().set_index("key")[["status", "attempt", "trial_key"]]
    assert before.sort_index().equals(after.sort_index())


def test_an_attempt_moved_aside_by_a_killed_run_is_indexed_by_the_next(tmp_path, monkeypatch):
    """A kill between moving an unfinished attempt aside and indexing it left that
    attempt out of the catalogue for good (found by the kill -9 loop above): the next
    run that claims the trial indexes it."""
    from shiphandling.experiments.lifecycle import TrialLifecycle, virtual_operator

    spec = load_protocol(protocol(tmp_path)).trials_for("P001")[0]
    study = tmp_path / "s"
    life = TrialLifecycle(study)
    claim = life.claim(spec)
    session = life.open(claim, virtual_operator(spec))
    session.writer._fh.close()
    claim.release()                                         # killed while it ran
    index = TrialLifecycle._index

    def killed_after_the_rename(self, folder, *a, **kw):
        if ".incomplete-" in Path(folder).name:
            raise KeyboardInterrupt
        return index(self, folder, *a, **kw)

    from shiphandling.experiments import trial_log
    trial_log._OPEN_HERE.clear()            # ... and its process is gone with it
    monkeypatch.setattr(TrialLifecycle, "_index", killed_after_the_rename)
    with pytest.raises(KeyboardInterrupt):
        run_trial(spec, study)
    monkeypatch.setattr(TrialLifecycle, "_index", index)
    (attempt,) = study.glob("P001/*.incomplete-1")
    with Catalogue(study) as cat:
        assert str(attempt.relative_to(study)) not in set(cat.frame().key)
    assert run_trial(spec, study)["status"] == "complete"
    assert_study_is_consistent(study)


@pytest.mark.parametrize("where", ["sidecar", "index"])
def test_a_sigterm_while_the_log_is_opened_ends_the_trial_aborted(tmp_path, monkeypatch,
                                                                   where):
    """A worker SIGTERMed just after its new log's sidecar was written (before the life
    cycle's open returned) left the trial ``running``, read as ``incomplete`` with no
    rows (seen in CI under load); it ends ``aborted`` as a trial cut later does."""
    from shiphandling.experiments import trial_log
    from shiphandling.experiments.lifecycle import TrialLifecycle

    spec = load_protocol(protocol(tmp_path)).trials_for("P001")[0]
    study = tmp_path / "s"
    if where == "sidecar":
        write = trial_log.write_json_atomic

        def written_then_terminated(path, meta):
            write(path, meta)
            if meta.get("status") == "running":
                raise SystemExit(143)

        monkeypatch.setattr(trial_log, "write_json_atomic", written_then_terminated)
    else:
        def terminated(self, session):
            raise SystemExit(143)

        monkeypatch.setattr(TrialLifecycle, "index_running", terminated)
    with pytest.raises(SystemExit):
        run_trial(spec, study)
    monkeypatch.undo()
    log = read_trial(study / spec.key)
    assert (log.status, log.meta.get("error")) == ("aborted", "SystemExit: 143")
    assert_study_is_consistent(study)
    assert run_trial(spec, study)["status"] == "complete"


def test_reindex_after_a_resume_keeps_the_real_trial(tmp_path):
    """--reconcile used to let the .incomplete-N copy (same key) overwrite the real row."""
    spec = load_protocol(protocol(tmp_path)).trials_for("P001")[0]
    study = tmp_path / "s"
    folder = study / spec.key
    shutil.copytree(ROOT / "tests" / "fixtures" / "legacy_v1" / "H001" /
                    "01-human-keyboard-A10-10", folder)          # an unfinished attempt
    meta = json.loads((folder / SIDECAR).read_text())
    (folder / SIDECAR).write_text(json.dumps(dict(meta, status="running", pid=1, host="x",
                                                  participant="P001", key=spec.key)))
    r = run_trial(spec, study)
    assert r["moved_aside"].endswith(".incomplete-1")
    listed = run_cli("trials", "list", study, "--reconcile", "--json")
    assert listed.returncode == 0, listed.stderr
    rows = {(d["trial"], d["attempt"]): d for d in json.loads(listed.stdout)}
    assert rows[(spec.trial, 0)]["status"] == "complete"
    assert rows[("keyboard-A10-10", 1)]["status"] == "incomplete"
    assert json.loads((study / r["moved_aside"].split(str(study) + "/")[1] / SIDECAR)
                      .read_text())["status"] == "incomplete"     # no longer claims running


def test_a_trial_missing_from_the_catalogue_is_indexed_by_resume(tmp_path):
    """A kill between finalising a log and indexing it (or a deleted row) used to leave
    a complete trial that resume skipped and nothing indexed again."""
    proto = protocol(tmp_path)
    study = tmp_path / "s"
    assert run_cli("simulate", "--protocol", proto, "--out", study).returncode == 0
    db = sqlite3.connect(study / CATALOGUE_FILE)
    db.execute("DELETE FROM trials")
    db.commit()
    db.close()
    r = run_cli("simulate", "--protocol", proto, "--out", study, "--json")
    assert r.returncode == 0 and all(x["skipped"] for x in json.loads(r.stdout))
    assert_study_is_consistent(study)


def test_aborted_and_killed_trials_appear_in_the_list(tmp_path):
    spec = load_protocol(protocol(tmp_path)).trials_for("P001")[0]
    study = tmp_path / "s"

    class Boom:
        raw = 0.0

        def __init__(self):
            self.k = 0

        def command(self, obs):
            self.k += 1
            if self.k > 50:
                raise RuntimeError("helm failed")
            return 0.0

    with pytest.raises(RuntimeError):
        run_trial(spec, study, helm=Boom())
    listed = json.loads(run_cli("trials", "list", study, "--json").stdout)
    assert [(d["trial"], d["status"], d["n_samples"]) for d in listed] == [(spec.trial, "aborted", 50)]


def test_a_trial_killed_before_it_was_indexed_is_listed(tmp_path):
    """A kill between opening a trial (sidecar ``running``, partial log) and indexing it
    used to leave it out of ``trials list`` (found by a kill -9 of a grouped batch):
    it is listed as incomplete from its sidecar, a live writer's as running, without
    writing the catalogue; a damaged sidecar there is named."""
    from shiphandling.experiments.lifecycle import TrialLifecycle, virtual_operator

    first, second = load_protocol(protocol(tmp_path)).trials_for("P001")
    study = tmp_path / "s"
    assert run_trial(first, study)["status"] == "complete"
    life = TrialLifecycle(study)
    claim = life.claim(second)
    session = life.open(claim, virtual_operator(second), index=False)
    try:
        listed = json.loads(run_cli("trials", "list", study, "--json").stdout)
        assert [(d["trial"], d["status"]) for d in listed] == [
            (first.trial, "complete"), (second.trial, "running")]     # its writer is alive
    finally:
        session.writer._fh.close()
        claim.release()                                 # the kernel's part in a kill -9
    r = run_cli("trials", "list", study, "--json")
    assert r.returncode == 0, r.stderr
    assert [(d["trial"], d["status"]) for d in json.loads(r.stdout)] == [
        (first.trial, "complete"), (second.trial, "incomplete")]
    with Catalogue(study) as cat:
        assert list(cat.frame().trial) == [first.trial]               # nothing written
    (claim.folder / SIDECAR).write_text("{not json")
    r = run_cli("trials", "list", study)
    assert r.returncode == 1 and str(claim.folder / SIDECAR) in r.stderr
    assert first.trial in r.stdout


def test_analyze_skips_a_trial_being_written(tmp_path):
    """analyze during a run analysed a trial still being written (its first rows, or
    none) and stored those scores in the catalogue; they outlived the trial's end."""
    from shiphandling.experiments.lifecycle import TrialLifecycle, virtual_operator

    first, second = load_protocol(protocol(tmp_path)).trials_for("P001")
    study = tmp_path / "s"
    assert run_trial(first, study)["status"] == "complete"
    life = TrialLifecycle(study)
    claim = life.claim(second)
    session = life.open(claim, virtual_operator(second))
    try:
        r = run_cli("analyze", study, "--json")
        assert r.returncode == 1
        assert [a["trial"] for a in json.loads(r.stdout)] == [first.trial]
        assert f"skipped: {claim.folder}: still being written by PID {os.getpid()}" in r.stderr
        with Catalogue(study) as cat:
            scores = cat.frame().set_index("trial")["rms_heading_deg"]
        assert scores[first.trial] > 0 and scores.isna()[second.trial]
        with Catalogue(study) as cat:          # as an analysis racing a resume would
            cat.set_scores(str(claim.folder.relative_to(study)), {"rms_heading_deg": 9.9})
    finally:
        life.finish(claim, session, "aborted", error="test")
    with Catalogue(study) as cat:
        scores = cat.frame().set_index("trial")["rms_heading_deg"]
    assert scores.isna()[second.trial], "scores of a partial log outlived the trial's end"
    assert scores[first.trial] > 0


# ---------------------------------------------------------------- identity
def test_resume_refuses_a_changed_spec_and_reruns_it_when_asked(tmp_path):
    study = tmp_path / "s"
    args = ["simulate", "--ship", "A10-10", "--sea", "heavy", "--seed", 1, "--out", study]
    assert run_cli(*args, "--duration", 120).returncode == 0
    r = run_cli(*args, "--duration", 60)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "another trial spec" in r.stderr and "duration_s 120.0 -> 60.0" in r.stderr
    r = run_cli(*args, "--duration", 60, "--rerun-changed", "--json")
    assert r.returncode == 0, r.stderr
    res = json.loads(r.stdout)[0]
    assert res["moved_aside"].endswith(".superseded-1") and res["n_samples"] == 1200
    old = read_trial(res["moved_aside"])
    assert old.status == "complete" and len(old.frame) == 2400       # kept, not lost
    df = Catalogue(study).frame()
    assert sorted(zip(df.attempt, df.n_samples)) == [(0, 1200), (1, 2400)]


@pytest.mark.parametrize("pair", [("P/001", "P_001"), ("Jürgen", "Jörgen"), ("a b", "a_b")])
def test_different_participant_ids_never_share_a_folder(tmp_path, pair):
    proto = protocol(tmp_path, names=("a",), ships=("A10-10",), duration=30.0)
    study = tmp_path / "s"
    for pid in pair:
        r = run_cli("simulate", "--protocol", proto, "--participant", pid, "--out", study,
                    "--json")
        assert r.returncode == 0, r.stderr
        assert not json.loads(r.stdout)[0]["skipped"]
    recorded = sorted(json.loads((f / SIDECAR).read_text())["participant"]
                      for f in current_trials(study))
    assert recorded == sorted(pair)
    assert all(study in f.parents for f in current_trials(study))


@pytest.mark.parametrize("pid", ["", "   ", "..", "../escape", "x" * 65, "tab\there"])
def test_bad_or_dangerous_participant_ids(tmp_path, pid):
    proto = protocol(tmp_path, names=("a",), ships=("A10-10",), duration=30.0)
    study = tmp_path / "s"
    r = run_cli("simulate", "--protocol", proto, "--participant", pid, "--out", study)
    assert "Traceback" not in r.stderr
    if r.returncode == 0:       # accepted ids stay inside the study folder
        assert pid in ("..", "../escape")
        assert all(study in f.parents for f in study.rglob(SIDECAR))
        assert not (tmp_path / "escape").exists()
    else:
        assert r.returncode == 2 and "participant id" in r.stderr


# -------------------------------------------------------------- damaged files
@pytest.fixture(scope="module")
def made(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("made")
    study = tmp / "s"
    assert run_cli("simulate", "--protocol", protocol(tmp), "--out", study).returncode == 0
    return study


def copy_of(made, tmp_path):
    study = tmp_path / "s"
    shutil.copytree(made, study)
    return study, current_trials(study)


def test_a_log_cut_to_half_its_rows_fails_replay_check(made, tmp_path):
    study, (a, b) = copy_of(made, tmp_path)
    csv = a / SAMPLES
    lines = csv.read_text().split("\n")
    csv.write_text("\n".join(lines[: len(lines) // 2]) + "\n")
    r = run_cli("replay", a, "--check")
    assert r.returncode == 1 and "n_samples" in r.stderr and "Traceback" not in r.stderr
    an = run_cli("analyze", study, "--json")
    # the cut file is not the one the sidecar recorded: not analysed, and said why
    # (issue 31; it used to be analysed from the rows left, with an integrity note)
    assert an.returncode == 1 and "not analysed" in an.stderr and "cut or edited" in an.stderr
    flagged = {d["trial"]: d["notes"] for d in json.loads(an.stdout)}
    assert list(flagged) == ["b"] and not any("integrity" in n for n in flagged["b"])
    listed = json.loads(run_cli("trials", "list", study, "--reconcile", "--json").stdout)
    assert [bool(d["problems"]) for d in listed] == [True, False]


def test_a_duplicated_row_is_flagged(made, tmp_path):
    study, (a, _) = copy_of(made, tmp_path)
    csv = a / SAMPLES
    lines = csv.read_text().split("\n")
    lines.insert(500, lines[500])
    del lines[-2]                      # same row count as the sidecar says
    csv.write_text("\n".join(lines))
    r = run_cli("replay", a, "--check")
    assert r.returncode == 1 and "line 502 repeats the row before it" in r.stderr


DAMAGED_SIDECARS = {
    "a JSON list": lambda m: [m],
    "a string spec": lambda m: dict(m, spec="E10-10"),
    "columns = 5": lambda m: dict(m, columns=5),
    "dt = 0": lambda m: dict(m, spec=dict(m["spec"], dt=0)),
    "dt = NaN": lambda m: dict(m, spec=dict(m["spec"], dt=float("nan"))),
    "garbage": None,
}


@pytest.mark.parametrize("damage", sorted(DAMAGED_SIDECARS))
def test_a_damaged_sidecar_is_one_line_and_the_study_goes_on(made, tmp_path, damage):
    study, (a, b) = copy_of(made, tmp_path)
    meta = json.loads((a / SIDECAR).read_text())
    change = DAMAGED_SIDECARS[damage]
    (a / SIDECAR).write_text("{garbage" if change is None else json.dumps(change(meta)))
    for cmd in (["replay", a, "--check"], ["analyze", a]):
        r = run_cli(*cmd)
        assert r.returncode in (1, 2) and "Traceback" not in r.stderr, r.stderr
        assert str(a / SIDECAR) in r.stderr
    r = run_cli("analyze", study, "--json")        # the good trial is still analysed
    assert r.returncode == 1 and "Traceback" not in r.stderr
    assert [d["trial"] for d in json.loads(r.stdout)] == ["b"]
    r = run_cli("trials", "reindex", study)
    assert r.returncode == 1 and str(a / SIDECAR) in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize("content", ["", "header-only"])
def test_an_empty_or_header_only_csv(made, tmp_path, content):
    study, (a, _) = copy_of(made, tmp_path)
    csv = a / SAMPLES
    csv.write_text("" if not content else csv.read_text().split("\n")[0] + "\n")
    r = run_cli("replay", a, "--check")
    assert r.returncode in (1, 2) and "Traceback" not in r.stderr
    assert str(a) in r.stderr


@pytest.mark.parametrize("damage", ["random bytes", "truncated", "a directory"])
def test_a_damaged_catalogue_is_a_clear_error_and_is_rebuilt(made, tmp_path, damage):
    study, folders = copy_of(made, tmp_path)
    cat = study / CATALOGUE_FILE
    for side in ("-wal", "-shm"):
        Path(str(cat) + side).unlink(missing_ok=True)
    if damage == "random bytes":
        cat.write_bytes(os.urandom(8192))
    elif damage == "truncated":
        cat.write_bytes(cat.read_bytes()[:1500])
    else:
        cat.unlink()
        cat.mkdir()
    r = run_cli("trials", "list", study)
    assert r.returncode == 2 and str(cat) in r.stderr and "reindex" in r.stderr
    assert "Traceback" not in r.stderr
    sim = run_cli("simulate", "--protocol",
                  protocol(tmp_path, names=("c",), ships=("A10-10",), duration=30.0, name="q.toml"),
                  "--out", study, "--participant", "P002")
    assert sim.returncode == 0 and "not indexed" in sim.stderr     # the trial is still written
    r = run_cli("trials", "reindex", study)
    assert r.returncode == 0 and "damaged" in r.stdout and "moved it to" in r.stdout, r.stderr
    assert list(study.glob(CATALOGUE_FILE + ".damaged-1*"))
    assert_study_is_consistent(study)
    assert len(Catalogue(study).frame()) == len(folders) + 1


# ------------------------------------------------------------ bad input
def test_text_booleans_are_refused(tmp_path):
    for key, where in (("practice", "block"), ("feedback", "trial"), ("rot_indicator", "trial")):
        trial = TRIAL.format(n="a", s="A10-10", d=30.0)
        if where == "trial":
            trial += f'{key} = "no"\n'
        path = tmp_path / f"{key}.toml"
        path.write_text('[study]\nname = "t"\n[[block]]\nname = "main"\n'
                        + (f'{key} = "no"\n' if where == "block" else "") + trial)
        r = run_cli("simulate", "--protocol", path, "--out", tmp_path / "s")
        assert r.returncode == 2 and key in r.stderr and "true or false" in r.stderr
        assert not (tmp_path / "s").exists()


def test_an_unsteerable_ship_is_refused_before_any_trial_is_written(tmp_path):
    (tmp_path / "wild.toml").write_text(
        '[[ship]]\nname = "wild"\nK_nd = -4.0\nT1_nd = -0.8\nT2_nd = 0.35\nT3_nd = 0.0\n'
        'loop_width_deg = 30.0\nL_over_V = 10.0\nTE = 6.0\nrate_max_degps = 2.0\n')
    proto = write_protocol(tmp_path / "p.toml",
                           TRIAL.format(n="fine", s="A10-10", d=30.0)
                           + TRIAL.format(n="hopeless", s="wild.toml", d=30.0),
                           extra='[virtual]\nkind = "pd"\n')
    r = run_cli("simulate", "--protocol", proto, "--out", tmp_path / "s")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "p.toml" in r.stderr and "hopeless" in r.stderr and "lead" in r.stderr
    assert not (tmp_path / "s").exists() or not list((tmp_path / "s").rglob(SIDECAR))


@pytest.mark.parametrize("args", [
    ["simulate", "--ship", "A10-10", "--sea", "calm", "--duration", "inf", "--out", "{tmp}"],
    ["simulate", "--ship", "A10-10", "--sea", "calm", "--duration", "1e9", "--out", "{tmp}"],
    ["simulate", "--ship", "A10-10", "--sea", "calm", "--duration", "nan", "--out", "{tmp}"],
    ["simulate", "--protocol", "{tiny_dt}", "--out", "{tmp}"],
    ["disturbance", "--sea", "heavy", "--ship", "A10-10", "--dt", "1e-7"],
    ["disturbance", "--sea", "heavy", "--ship", "A10-10", "--duration", "20000", "--dt", "0.001"],
    ["batch", "--protocol", "{proto}", "--participants", "10000000", "--out", "{tmp}"],
    ["simulate", "--ship", "A10-10", "--sea", "calm", "--participant", "", "--out", "{tmp}"],
    ["ships", "--band", "inf"],
    ["ships", "--band", "0"],
    ["allocation", "compare", "--slew-rate", "0"],
    ["allocation", "compare", "--slew-rate", "nan"],
    ["allocation", "compare", "--slew-rate", "-5"],
    ["allocation", "regions", "--samples", "0"],
    ["allocation", "solve", "--theta-max", "nan", "--tau", "1,0,0"],
    ["allocation", "solve", "--tau-file", "{header_only}"],
    ["autopilot", "powerloss", "--td", "inf"],
    ["autopilot", "powerloss", "--n-omega", "0"],
    ["autopilot", "map", "--kp-max", "-1"],
    ["autopilot", "map", "--n", "0"],
    ["autopilot", "oscillation", "--nonlinearity", "dualgain", "--low-gain", "nan"],
    ["autopilot", "oscillation", "--nonlinearity", "deadband", "--width", "inf"],
    ["replay", "{tmp}", "--sector", "inf"],
    ["batch", "--protocol", "{proto}", "--participants", "2", "--workers", "0", "--out", "{tmp}"],
], ids=lambda a: " ".join(a[:4]))
def test_out_of_range_options_are_refused_quickly(tmp_path, args):
    tiny = write_protocol(tmp_path / "tiny.toml", TRIAL.format(n="a", s="A10-10", d=30.0),
                          extra="dt = 1e-9")
    header = tmp_path / "h.csv"
    header.write_text("X,Y,N\n")
    subs = {"{tmp}": str(tmp_path / "s"), "{tiny_dt}": str(tiny), "{header_only}": str(header),
            "{proto}": str(protocol(tmp_path))}
    t0 = time.monotonic()
    r = run_cli(*[subs.get(a, a) for a in args], timeout=60)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert time.monotonic() - t0 < 30
    assert "Traceback" not in r.stderr and r.stderr.strip()
    assert "nan" not in r.stdout.lower() and "inf" not in r.stdout.lower()


def test_ctrl_c_ends_with_one_line_and_keeps_the_trial_as_aborted(tmp_path):
    study = tmp_path / "s"
    p = subprocess.Popen([sys.executable, "main.py", "simulate", "--ship", "A10-10", "--sea",
                          "heavy", "--duration", "20000", "--out", str(study)], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=ctrl_c_as_in_a_terminal)
    wait_until(lambda: list(study.rglob(PART)), 300, "the trial to open")
    time.sleep(0.3)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(30)
    assert p.returncode == 130 and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1 and "interrupted" in err
    (folder,) = current_trials(study)
    log = read_trial(folder)
    assert log.status == "aborted" and 0 < len(log.frame) < 400000 and not log.problems
    assert Catalogue(study).frame().status.tolist() == ["aborted"]


def test_a_stale_display_is_refused_within_seconds(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("SDL_VIDEODRIVER", "WAYLAND_DISPLAY")}
    env["DISPLAY"] = ":97"                      # nothing listens there
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "main.py", "trial", "--participant", "P1", "--out",
                        str(tmp_path / "s")], cwd=ROOT, env=env, capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 2 and "cannot open the display" in r.stderr
    assert time.monotonic() - t0 < 10 and "Traceback" not in r.stderr


def _settled(study: Path) -> bool:
    """Every trial folder complete, no partial log, and the catalogue lists them so."""
    folders = current_trials(study)
    if not folders or list(study.rglob(PART)):
        return False
    if not all(read_trial(f).status == "complete" for f in folders):
        return False
    try:
        with Catalogue(study) as cat:
            df = cat.frame()
    except Exception:          # being written by a worker
        return False
    keys = {str(f.relative_to(study)) for f in folders}
    return keys <= set(df.key) and set(df[df.key.isin(keys)].status) == {"complete"}


@pytest.mark.slow
def test_a_dask_client_killed_mid_batch_leaves_only_complete_trials(tmp_path):
    """Tasks queued when the client dies never start; the ones running finish their
    trials (complete, indexed logs); nothing is left half-written or running. Trials
    run two to a task here (``--group-size 2``), so 8 trials are 4 tasks on 2 workers."""
    dask = pytest.importorskip("dask.distributed")
    # long enough that the first tasks are still stepping when the client is killed
    # (the kill waits for their logs to open, not for a wall-clock moment); their logs
    # are written before the test ends, so shorter is faster
    proto = protocol(tmp_path, names=("a",), ships=("A10-10",), duration=4000.0)
    study = tmp_path / "s"
    with dask.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None) as cluster:
        p = subprocess.Popen([sys.executable, "main.py", "batch", "--protocol", str(proto),
                              "--participants", "8", "--out", str(study), "--scheduler",
                              cluster.scheduler_address, "--group-size", "2"], cwd=ROOT,
                             stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
        wait_until(lambda: list(study.rglob(PART)), 300, "a trial to open on the workers")
        p.send_signal(signal.SIGKILL)
        p.wait(30)
        # the tasks running when the client died finish their trials and index them: poll
        # for that state (a busy machine takes several times longer than an idle one)
        wait_until(lambda: _settled(study), 900, "the running tasks to finish their trials",
                   poll_s=0.5)
    folders = current_trials(study)
    assert 1 <= len(folders) < 8
    assert all(read_trial(f).status == "complete" for f in folders)
    assert_study_is_consistent(study)
