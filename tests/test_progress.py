"""Progress bars with ETA (issue 18 item 6): drawn on a terminal (forced here), never on
a pipe or with --quiet, and never on stdout (where --json goes)."""

from __future__ import annotations

import io
import os
import subprocess
import sys

from helpers import ROOT

from shiphandling.experiments.progress import Progress, progress_wanted


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_bar_shows_count_rate_and_eta_on_a_terminal_only():
    tty = _Tty()
    bar = Progress(4, "trials", stream=tty)
    for ok in (True, False, True, True):
        bar.advance(ok)
    bar.close()
    out = tty.getvalue()
    assert "4/4 trials" in out and "1 failed" in out and "<" in out     # elapsed<remaining
    pipe = io.StringIO()
    Progress(3, stream=pipe).close()
    assert pipe.getvalue() == ""
    assert not progress_wanted(quiet=True, stream=tty)


def test_analyze_draws_its_bar_on_stderr_and_quiet_turns_it_off(tmp_path):
    run = lambda *a, **env: subprocess.run(  # noqa: E731
        [sys.executable, "main.py", *a], cwd=ROOT, capture_output=True, text=True,
        env={**os.environ, **env}, timeout=300)
    assert run("simulate", "--ship", "A10-4", "--sea", "heavy", "--duration", "30",
               "--out", str(tmp_path)).returncode == 0
    r = run("analyze", str(tmp_path), "--json", SHIPHANDLING_PROGRESS="1")
    assert r.stdout.lstrip().startswith("[") and "trials analysed" not in r.stdout
    shown = run("analyze", str(tmp_path), SHIPHANDLING_PROGRESS="1")
    assert "1/1 trials analysed" in shown.stderr
    quiet = run("analyze", str(tmp_path), "--quiet", SHIPHANDLING_PROGRESS="1")
    assert "trials analysed" not in quiet.stderr
