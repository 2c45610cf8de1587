"""The experimenter's live monitor (issue 19): it follows a trial another process is
writing from its start to its end, a note typed into it reaches that trial's report,
and it never touches the trial's log files."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pygame
import pytest
from helpers import ROOT, run_cli

from shiphandling.experiments.follow import StudyFollower
from shiphandling.experiments.notes import add_note, notes_path, read_notes
from shiphandling.experiments.trial_log import SAMPLES, SIDECAR
from shiphandling.ui.monitor import Monitor, render_png

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")


def _type(text: str) -> None:
    for ch in text:
        pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=ord(ch.lower()) if ch.isalpha()
                                             else pygame.K_SPACE if ch == " " else 0,
                                             unicode=ch, mod=0))
    pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=pygame.K_RETURN, unicode="\r", mod=0))


def test_monitor_follows_another_process_and_its_note_reaches_the_report(tmp_path):
    study = tmp_path / "study"
    writer = subprocess.Popen(
        [sys.executable, "main.py", "simulate", "--ship", "A10-4", "--sea", "heavy",
         "--duration", "90", "--out", str(study), "--speed", "15"], cwd=ROOT,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    pygame.display.init()
    pygame.font.init()
    screen = pygame.display.set_mode((1280, 800))
    mon = Monitor(study, screen)
    seen, noted, deadline = [], None, time.monotonic() + 120
    try:
        while time.monotonic() < deadline:
            mon.step()
            cur = mon.current
            if cur is not None:
                seen.append((cur.status, cur.t_s))
                if noted is None and cur.status == "running" and 20 < cur.t_s < 60:
                    _type("helmsman looked away")
                    mon.step()
                    noted = read_notes(cur.folder)
                if cur.status == "complete" and writer.poll() is not None:
                    break
            time.sleep(0.05)
    finally:
        writer.wait(timeout=60)
    assert writer.returncode == 0, writer.stderr.read()
    running = [t for st, t in seen if st == "running"]
    assert running and running[0] < 30 and len(set(running)) > 3     # watched it grow
    assert seen[-1][0] == "complete" and seen[-1][1] == pytest.approx(90 - 0.05)
    assert mon.current.analysis is not None and mon.current.analysis["rms_heading_deg"] > 0
    assert mon.study_rows and mon.study_rows[-1]["rms_heading_deg"] == \
        pytest.approx(mon.current.analysis["rms_heading_deg"])
    assert noted and noted[0]["text"] == "helmsman looked away" and 20 < noted[0]["t_s"] < 60
    folder = mon.current.folder
    # beside the trial, not in it
    assert notes_path(folder).parent == folder.parent
    assert sorted(p.name for p in folder.iterdir() if not p.name.startswith(".")) == \
        sorted([SIDECAR, SAMPLES])
    assert run_cli("replay", str(folder), "--check").returncode == 0
    r = run_cli("analyze", str(study), "--report", str(tmp_path / "report"), "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)[0]
    assert d["experimenter_notes"][0]["text"] == "helmsman looked away"
    page = next((tmp_path / "report").glob("*/index.html")).read_text()
    assert "experimenter notes" in page and "helmsman looked away" in page


def test_monitor_png_of_an_empty_and_a_finished_study(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    png = render_png(empty, tmp_path / "empty.png")
    assert png.stat().st_size > 1000
    r = run_cli("simulate", "--ship", "A10-10", "--sea", "heavy", "--duration", "30",
                "--out", str(tmp_path / "s"))
    assert r.returncode == 0
    out = run_cli("monitor", str(tmp_path / "s"), "--png", str(tmp_path / "after.png"))
    assert out.returncode == 0 and (tmp_path / "after.png").exists()
    assert "pygame" not in out.stdout.lower()            # no banner
    note = run_cli("monitor", str(tmp_path / "s"), "--note", "end of session")
    assert note.returncode == 0 and "end of session" in note.stdout
    cur = StudyFollower(tmp_path / "s").poll()
    assert [n["text"] for n in cur.notes] == ["end of session"]


@pytest.mark.parametrize("args, message", [
    (["--note", "   "], "needs some text"),
    (["--note", "x" * 400], "at most 300"),
])
def test_bad_notes_are_refused(tmp_path, args, message):
    r = run_cli("simulate", "--ship", "A10-10", "--sea", "heavy", "--duration", "10",
                "--out", str(tmp_path))
    assert r.returncode == 0
    bad = run_cli("monitor", str(tmp_path), *args)
    assert bad.returncode == 2 and message in bad.stderr and "Traceback" not in bad.stderr


def test_monitor_refuses_a_missing_study(tmp_path):
    r = run_cli("monitor", str(tmp_path / "nope"), "--png", str(tmp_path / "x.png"))
    assert r.returncode == 2 and "no study folder" in r.stderr


def test_add_note_outside_a_trial_is_refused(tmp_path):
    with pytest.raises(ValueError, match="no trial folder"):
        add_note(Path(tmp_path) / "missing", "text", 1.0)


def test_station_on_a_display_that_does_not_exist_is_refused_by_name(tmp_path):
    from shiphandling.experiments.protocol import DEFAULT_PROTOCOL, load_protocol
    from shiphandling.ui.station import DisplayError, Station

    with pytest.raises(DisplayError, match="--display 5: this machine has 1 display"):
        Station(load_protocol(DEFAULT_PROTOCOL()), tmp_path, participant="x", display=5)


def test_a_trial_written_on_another_machine_counts_as_running_while_it_grows(tmp_path):
    """The writer's lock may not be visible across machines: a sidecar that says running
    with samples changed in the last seconds is shown running; a stale one incomplete."""
    r = run_cli("simulate", "--ship", "A10-10", "--sea", "heavy", "--duration", "10",
                "--out", str(tmp_path), "--json")
    folder = Path(json.loads(r.stdout)[0]["path"])
    meta = json.loads((folder / SIDECAR).read_text())
    meta.update(status="running", host="bridge-pc-2", pid=1)
    (folder / SIDECAR).write_text(json.dumps(meta))
    assert StudyFollower(tmp_path).poll().status == "running"
    old = time.time() - 60
    for p in (folder / SIDECAR, folder / SAMPLES):
        os.utime(p, (old, old))
    assert StudyFollower(tmp_path).poll().status == "incomplete"


def test_text_after_pygame_quit_and_reinit_does_not_crash():
    """pygame.quit() frees every Font; the text cache must not reuse them (the suite
    segfaulted in a station test after a test had called pygame.quit())."""
    code = ("import os; os.environ['SDL_VIDEODRIVER'] = 'dummy'\n"
            "from shiphandling.ui.drawing.instruments import text\nimport pygame\n"
            "for word in ('first', 'second'):\n"
            "    pygame.display.init(); pygame.font.init()\n"
            "    s = pygame.display.set_mode((200, 100)); text(s, word, (50, 50), 20)\n"
            "    pygame.quit()\nprint('survived')\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0 and "survived" in r.stdout, r.stderr[-500:]


def test_a_damaged_trial_is_named_on_the_monitor_and_no_note_is_written(tmp_path):
    r = run_cli("simulate", "--ship", "A10-10", "--sea", "heavy", "--duration", "10",
                "--out", str(tmp_path), "--json")
    folder = Path(json.loads(r.stdout)[0]["path"])
    (folder / SIDECAR).write_text("garbage{")
    mon = Monitor(tmp_path, pygame.Surface((900, 600)))
    mon.poll(force=True)
    mon.draw()
    assert mon.current is None and "not valid JSON" in mon.follower.error
    note = run_cli("monitor", str(tmp_path), "--note", "x")
    assert note.returncode == 2 and "not valid JSON" in note.stderr
    assert not notes_path(folder).exists()


def test_notes_follow_their_attempt_when_a_trial_is_rerun(tmp_path):
    """--rerun-changed moves the old attempt aside; its notes go with it and the new
    attempt starts without them (a note never lands on the wrong trial)."""
    args = ["simulate", "--ship", "A10-10", "--sea", "heavy", "--seed", 1, "--out", tmp_path]
    first = json.loads(run_cli(*args, "--duration", 20, "--json").stdout)[0]
    add_note(Path(first["path"]), "first attempt: helm sticky", 5.0)
    second = json.loads(run_cli(*args, "--duration", 10, "--rerun-changed", "--json").stdout)[0]
    old = Path(second["moved_aside"])
    assert [n["text"] for n in read_notes(old)] == ["first attempt: helm sticky"]
    assert read_notes(Path(second["path"])) == []
