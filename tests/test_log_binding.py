"""A log bound to its sidecar, its folder and its person (issue 31): each test is one
of the fault-injection cases that passed silently before."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import ROOT, run_cli, wait_until, write_protocol

from shiphandling.experiments.locks import lock_path
from shiphandling.experiments.trial_log import PART, SAMPLES, SIDECAR, read_trial

TRIAL = ('[[block.trial]]\nname = "{n}"\nship = "A10-10"\nsea = "heavy"\nduration_s = {d}\n'
         'run_in_s = 10.0\n')


def protocol(tmp_path, names=("t1",), duration=300.0):
    return write_protocol(tmp_path / "p.toml",
                          "".join(TRIAL.format(n=n, d=duration) for n in names))


# ------------------------------------------------------------------ 1. locks
def test_a_deleted_lock_file_does_not_let_a_second_writer_take_a_live_trial(tmp_path):
    """The issue's repro: rm the .lock while a trial runs, run the same command again.
    The second run used to move the live trial aside; the trial marked complete ended
    with writer A's sidecar and writer B's samples."""
    study = tmp_path / "s"
    cmd = [sys.executable, "main.py", "simulate", "--ship", "A10-10", "--sea", "heavy",
           "--duration", "300", "--participant", "P001", "--group-size", "1", "--speed", "20",
           "--out", str(study)]
    a = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    try:
        part = wait_until(lambda: list(study.rglob(PART)), 300, "writer A to open the trial")
        folder = part[0].parent
        lock_path(folder).unlink()
        b = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300)
        assert a.poll() is None, "writer A ended before writer B tried: the test proves nothing"
        assert b.returncode == 1, b.stderr
        assert f"PID {a.pid}" in b.stdout + b.stderr and "is alive" in b.stdout + b.stderr
        assert not list(folder.parent.glob("*.incomplete-*")), "the live trial was moved aside"
        out, err = a.communicate(300)
        assert a.returncode == 0, err
    finally:
        if a.poll() is None:
            a.kill()
    log = read_trial(folder)
    assert log.status == "complete" and log.meta["pid"] == a.pid and not log.problems
    assert run_cli("replay", folder, "--check").returncode == 0


def test_a_writer_whose_folder_was_moved_under_it_does_not_mark_it_complete(tmp_path):
    from shiphandling.experiments.trial_log import TrialLogError, TrialLogWriter

    folder = tmp_path / "P1" / "01-main-a"
    w = TrialLogWriter(folder, {"spec": {"dt": 0.05}}, columns=("t_s", "event"), dt=0.05).open()
    w.write_row((0.0, ""))
    folder.rename(tmp_path / "P1" / "01-main-a.incomplete-1")
    folder.mkdir()                                  # a second writer's new folder
    (folder / "marker").write_text("B")
    with pytest.raises(TrialLogError, match="moved or replaced"):
        w.close("complete")
    assert not (folder / SIDECAR).exists() and (folder / "marker").exists()
    moved = json.loads((tmp_path / "P1" / "01-main-a.incomplete-1" / SIDECAR).read_text())
    assert moved["status"] == "running"


def test_a_running_sidecar_of_a_dead_writer_is_still_moved_aside(tmp_path):
    """The liveness proof must not block resume after a kill -9 (PID gone), nor after a
    reboot (another boot id), nor when the PID was reused (another start time)."""
    from shiphandling.experiments.trial_log import writer_may_live

    folder = tmp_path / "t"
    folder.mkdir()
    (folder / PART).write_text("t_s,event\n")
    me = {"host": os.uname().nodename}
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    assert writer_may_live(folder, {**me, "pid": dead.pid}) is None
    parent = os.getppid()
    assert writer_may_live(folder, {**me, "pid": parent}) is not None
    assert writer_may_live(folder, {**me, "pid": parent, "boot_id": "another-boot"}) is None
    assert writer_may_live(folder, {**me, "pid": parent, "pid_start": -5}) is None
    other = {"host": "another-host", "pid": 1}
    assert "cannot be seen from here" in writer_may_live(folder, other)
    os.utime(folder / PART, (1, 1))                      # samples long unchanged
    assert writer_may_live(folder, other) is None


# ------------------------------------------------- 2-3. bound to sidecar, folder, person
@pytest.fixture(scope="module")
def made_two(tmp_path_factory):
    base = tmp_path_factory.mktemp("two")
    study = base / "s"
    r = run_cli("batch", "--protocol", protocol(base), "--participants", 2, "--vary-seed",
                "--out", study, "--quiet")
    assert r.returncode == 0, r.stderr
    return study


@pytest.fixture()
def two(made_two, tmp_path):
    """A fresh copy of a two-participant study (made once) for each test to damage."""
    study = tmp_path / "s"
    shutil.copytree(made_two, study)
    return study


def _check(folder):
    return run_cli("replay", folder, "--check")


def test_a_copied_samples_file_fails_every_check(two):
    """The issue's repro: P002's samples.csv copied over P001's passed replay --check,
    analyze and trials reindex."""
    one, other = two / "P001" / "01-main-t1", two / "P002" / "01-main-t1"
    shutil.copy(other / SAMPLES, one / SAMPLES)
    r = _check(one)
    assert r.returncode == 1 and "is not the file its sidecar recorded" in r.stderr
    a = run_cli("analyze", two, "--json")
    assert a.returncode == 1 and "P001/01-main-t1" in a.stderr and "not analysed" in a.stderr
    assert [d["key"] for d in json.loads(a.stdout)] == ["P002/01-main-t1"]
    run_cli("trials", "reindex", two)
    rows = {d["key"]: d for d in json.loads(run_cli("trials", "list", two, "--json").stdout)}
    assert "is not the file its sidecar recorded" in rows["P001/01-main-t1"]["problems"]
    assert rows["P002/01-main-t1"]["problems"] is None


def test_an_edited_spec_or_a_cut_log_fails_replay_check(two):
    folder = two / "P001" / "01-main-t1"
    meta = json.loads((folder / SIDECAR).read_text())
    edited = json.loads(json.dumps(meta))
    edited["spec"]["duration_s"] = 120.0
    (folder / SIDECAR).write_text(json.dumps(edited))
    r = _check(folder)
    assert r.returncode == 1 and "does not give its recorded fingerprint" in r.stderr
    # cut to 600 rows with n_samples edited to match: the rows agree with the sidecar,
    # the file is not the one recorded
    (folder / SIDECAR).write_text(json.dumps({**meta, "n_samples": 600}))
    lines = (folder / SAMPLES).read_text().splitlines(keepends=True)
    (folder / SAMPLES).write_text("".join(lines[:601]))
    r = _check(folder)
    assert r.returncode == 1 and "is not the file its sidecar recorded" in r.stderr


def test_the_recorded_checksum_is_the_files_and_a_fresh_log_passes(two):
    import hashlib

    for folder in (two / "P001" / "01-main-t1", two / "P002" / "01-main-t1"):
        meta = json.loads((folder / SIDECAR).read_text())
        assert meta["samples_sha256"] == hashlib.sha256((folder / SAMPLES).read_bytes()).hexdigest()
        log = read_trial(folder)
        assert (meta["first_t_s"], meta["last_t_s"]) == (log.frame.t_s.iloc[0], log.frame.t_s.iloc[-1])
        assert not log.problems and _check(folder).returncode == 0


def test_a_sidecar_edited_to_another_participant_is_refused(two):
    folder = two / "P001" / "01-main-t1"
    meta = json.loads((folder / SIDECAR).read_text())
    (folder / SIDECAR).write_text(json.dumps({**meta, "participant": "P999"}))
    listed = run_cli("trials", "list", two)
    assert listed.returncode == 1 and "records participant 'P999'" in listed.stderr
    a = run_cli("analyze", two, "--json")
    assert a.returncode == 1 and "records participant 'P999'" in a.stderr
    assert "P999" not in a.stdout


def test_a_folder_copied_into_another_participant_is_refused(two):
    shutil.copytree(two / "P001" / "01-main-t1", two / "P002" / "02-main-t1")
    listed = run_cli("trials", "list", two, "--json")
    assert listed.returncode == 1 and "move it back to P001/01-main-t1" in listed.stderr
    rows = {d["key"]: d for d in json.loads(listed.stdout)}
    assert "move it back" in rows["P002/02-main-t1"]["problems"]
    a = run_cli("analyze", two, "--json")
    assert a.returncode == 1
    assert sorted(d["key"] for d in json.loads(a.stdout)) == ["P001/01-main-t1", "P002/01-main-t1"]


# ----------------------------------------------------------- 4. busy, read-only
HOLD = ("import sqlite3, sys, time\n"
        "db = sqlite3.connect(sys.argv[1], isolation_level=None)\n"
        "db.execute('BEGIN EXCLUSIVE'); print('held', flush=True); time.sleep(float(sys.argv[2]))\n")


def test_a_busy_catalogue_is_not_moved_aside_as_damaged(two):
    from shiphandling.experiments.catalogue import CATALOGUE_FILE

    cat = two / CATALOGUE_FILE
    before = cat.read_bytes()
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(cat), "30"],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        env = dict(os.environ, SHIPHANDLING_CATALOGUE_WAIT_S="1")
        r = subprocess.run([sys.executable, "main.py", "trials", "reindex", str(two)], cwd=ROOT,
                           capture_output=True, text=True, env=env, timeout=120)
        assert r.returncode != 0 and "Traceback" not in r.stderr
        assert "is busy" in r.stderr and f"PID {holder.pid}" in r.stderr, r.stderr
        assert "not damaged" in r.stderr
        assert not list(two.glob(f"{CATALOGUE_FILE}.damaged-*"))
    finally:
        holder.kill()
        holder.wait()
    assert cat.read_bytes() == before
    r = run_cli("trials", "reindex", two)
    assert r.returncode == 0 and "damaged" not in r.stdout


def test_a_read_only_study_can_be_listed_analysed_elsewhere_and_exported(two, tmp_path,
                                                                         monkeypatch):
    """As root (CI) permissions do not stop writes, so the study is made read-only for
    the project's checks (os.access); as another user the folders really are."""
    from shiphandling.experiments import catalogue as catalogue_module
    from shiphandling.experiments import export as export_module
    from shiphandling.experiments.analyze import analyze_paths
    from shiphandling.experiments.catalogue import CatalogueError, listing, rebuild
    from shiphandling.experiments.export import export_study

    assert run_cli("analyze", two).returncode == 0
    before = {p: p.read_bytes() for p in two.rglob("*") if p.is_file()}
    real_access = os.access

    def no_writes(path, mode, *a, **k):
        inside = Path(path).resolve().is_relative_to(two.resolve())
        return False if inside and mode & os.W_OK else real_access(path, mode, *a, **k)

    for root, dirs, files in os.walk(two):
        for name in dirs + files:
            os.chmod(Path(root) / name, 0o555 if name in dirs else 0o444)
    os.chmod(two, 0o555)
    monkeypatch.setattr(catalogue_module.os, "access", no_writes)
    monkeypatch.setattr(export_module.os, "access", no_writes)
    try:
        problems, df, _ = listing(two)
        assert not problems and sorted(df.status) == ["complete", "complete"]
        res = analyze_paths([two], report_dir=tmp_path / "report")
        assert len(res.analyses) == 2 and res.report.exists()
        assert any("read-only" in e for e in res.catalogue_errors)
        out = export_study(two, tmp_path / "export")
        assert out["trials"] == 2
        with pytest.raises(CatalogueError, match="cannot be written"):
            rebuild(two)
    finally:
        for root, dirs, files in os.walk(two):
            os.chmod(root, 0o755)
            for name in files:
                os.chmod(Path(root) / name, 0o644)
    assert {p: p.read_bytes() for p in two.rglob("*") if p.is_file()} == before


def test_a_row_whose_folder_is_gone_is_listed_missing(two):
    shutil.rmtree(two / "P002" / "01-main-t1")
    rows = {d["key"]: d for d in json.loads(run_cli("trials", "list", two, "--json").stdout)}
    assert rows["P002/01-main-t1"]["status"] == "missing"
    assert rows["P001/01-main-t1"]["status"] == "complete"
    (two / "P001" / "01-main-t1" / SIDECAR).write_text("{garbled")
    listed = run_cli("trials", "list", two, "--json")
    rows = {d["key"]: d for d in json.loads(listed.stdout)}
    assert listed.returncode == 1 and rows["P001/01-main-t1"]["status"] == "unreadable"
    assert "not valid JSON" in listed.stderr


# --------------------------------------------------------------- 5. running
def test_the_catalogue_records_running_from_the_writers_own_status(tmp_path):
    import sqlite3

    from shiphandling.experiments.catalogue import CATALOGUE_FILE, listing
    from shiphandling.experiments.lifecycle import TrialLifecycle, virtual_operator
    from shiphandling.experiments.protocol import load_protocol

    spec = load_protocol(protocol(tmp_path)).trials_for("P001")[0]
    life = TrialLifecycle(tmp_path / "s")
    claim = life.claim(spec)
    session = life.open(claim, virtual_operator(spec))
    for _ in range(10):
        session.step()
    db = sqlite3.connect(tmp_path / "s" / CATALOGUE_FILE)
    assert db.execute("SELECT status FROM trials").fetchall() == [("running",)]
    assert listing(tmp_path / "s")[1].status.tolist() == ["running"]
    # the log is finished but the process dies before indexing it (the kills' 6 of 20)
    life._index = lambda *a, **k: None
    while not session.done:
        session.step()
    life.finish(claim, session, "complete")
    assert db.execute("SELECT status FROM trials").fetchall() == [("running",)]
    assert listing(tmp_path / "s")[1].status.tolist() == ["complete"]


# ------------------------------------------------------------- 7. ids, numbers
def test_one_person_typed_two_ways_is_one_participant(tmp_path):
    import unicodedata

    study = tmp_path / "s"
    for pid in (unicodedata.normalize("NFC", "Jürgen"), unicodedata.normalize("NFD", "Jürgen"),
                " Jürgen "):
        r = run_cli("simulate", "--ship", "A10-10", "--sea", "heavy", "--duration", 60,
                    "--participant", pid, "--out", study)
        assert r.returncode == 0, r.stderr
    assert [p.name for p in study.iterdir() if p.is_dir()] == ["J%C3%BCrgen"]
    listed = json.loads(run_cli("trials", "list", study, "--json").stdout)
    assert [d["participant"] for d in listed] == ["Jürgen"]


def test_a_folder_name_too_long_is_refused_before_anything_runs(tmp_path):
    long = "ü" * 60                      # 60 characters, 540 bytes percent-encoded
    proto = write_protocol(tmp_path / "p.toml", TRIAL.format(n=long, d=60.0))
    r = run_cli("batch", "--protocol", proto, "--participants", 2, "--out", tmp_path / "s")
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "folder name" in r.stderr and "bytes" in r.stderr
    assert not (tmp_path / "s").exists() or not list((tmp_path / "s").rglob(SIDECAR))


@pytest.mark.parametrize("text, says", [
    ('course_deg = 1e300', "course_deg must be <= 360"),
    ('course_deg = nan', "course_deg must be a finite number"),
    ('multisine_band = [0.01, 1e300]', "multisine_band must be [lo, hi]"),
    ('rest_s = 1e300', "beyond any sensible value")], ids=["course", "nan", "band", "rest"])
def test_every_numeric_protocol_value_is_range_checked(tmp_path, text, says):
    body = TRIAL.format(n="t1", d=60.0) + text + "\n"
    if text.startswith("rest_s"):
        body = text + "\n" + TRIAL.format(n="t1", d=60.0)
    proto = write_protocol(tmp_path / "p.toml", body)
    r = run_cli("simulate", "--protocol", proto, "--out", tmp_path / "s")
    assert r.returncode == 2 and says in r.stderr and "p.toml" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr and "np.float64" not in r.stderr


def test_a_binary_protocol_file_is_named(tmp_path):
    bad = tmp_path / "protocol.toml"
    bad.write_bytes(b"\xff\xfe\x00binary")
    r = run_cli("simulate", "--protocol", bad, "--out", tmp_path / "s")
    assert r.returncode == 2 and str(bad) in r.stderr and "not UTF-8 text" in r.stderr
    assert "codec" not in r.stderr


def test_a_section_that_is_not_a_table_is_named_as_such(tmp_path):
    p = tmp_path / "p.toml"
    p.write_text('study = "notatable"\n[[block]]\nname = "main"\n' + TRIAL.format(n="t", d=60.0))
    r = run_cli("simulate", "--protocol", p, "--out", tmp_path / "s")
    assert r.returncode == 2 and "[study] must be a table" in r.stderr
    assert "unknown key" not in r.stderr


def test_messages_show_plain_numbers_not_numpy_reprs(tmp_path):
    """A hand-edited t_s was named as 't_s = np.float64(25.0)'."""
    study = tmp_path / "s"
    r = run_cli("simulate", "--ship", "A10-10", "--sea", "heavy", "--duration", 60,
                "--out", study, "--json")
    folder = Path(json.loads(r.stdout)[0]["path"])
    lines = (folder / SAMPLES).read_text().split("\n")
    fields = lines[10].split(",")
    fields[0] = "25.0"
    lines[10] = ",".join(fields)
    (folder / SAMPLES).write_text("\n".join(lines))
    out = run_cli("replay", folder, "--check")
    assert out.returncode == 1 and "t_s = 25.0 where" in out.stderr
    assert "np.float64" not in out.stderr + out.stdout and "Warning" not in out.stderr


def test_the_participant_form_lives_beside_the_trials_however_the_id_was_typed(tmp_path):
    import unicodedata

    from shiphandling.experiments.participants import participant_file, save_participant

    nfd = unicodedata.normalize("NFD", "Jürgen ")
    path = save_participant(tmp_path, nfd, {"age": "30-39"})
    assert path == participant_file(tmp_path, "Jürgen") == tmp_path / "J%C3%BCrgen" / "participant.json"
    assert json.loads(path.read_text())["participant"] == "Jürgen"
