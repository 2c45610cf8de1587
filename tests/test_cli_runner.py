"""The suite's command runner (tests/helpers.py:run_cli) runs ``main.py`` in the test
process; here it is held to what a separate ``python main.py`` prints and returns, and
to leaving the test process as it found it (issue 29 item 3: the suite's time)."""
from __future__ import annotations

import os
import signal

import pytest
from helpers import ROOT, run_cli

CASES = [
    ("ships", "A10-10", "--json"),                        # a result on stdout, exit 0
    ("ships", "NOPE"),                                    # a one-line error, exit 2
    ("analyze", "--segment-s"),                           # argparse's usage error, exit 2
    ("--version",),                                       # argparse's SystemExit(0)
    ("disturbance", "--sea", "heavy", "--ship", "A10-10", "--duration", "-5"),
]


@pytest.mark.parametrize("args", CASES, ids=[" ".join(a) for a in CASES])
def test_a_command_here_prints_and_returns_what_its_own_process_does(args):
    here, there = run_cli(*args), run_cli(*args, process=True)
    assert (here.returncode, here.stdout, here.stderr) == (
        there.returncode, there.stdout, there.stderr)


def test_a_command_leaves_the_environment_folder_and_signals_as_they_were(tmp_path):
    """``analyze --figure-format svg`` sets the figure format in the environment for its
    workers; left set, it made a later test's report draw SVG pages instead of PNG."""
    log = tmp_path / "s"
    assert run_cli("simulate", "--ship", "A10-10", "--sea", "heavy", "--duration", "30",
                   "--out", log).returncode == 0
    before = (dict(os.environ), os.getcwd(), signal.getsignal(signal.SIGTERM))
    os.chdir(tmp_path)
    try:
        r = run_cli("analyze", log, "--report", tmp_path / "r", "--figure-format", "svg")
        assert r.returncode == 0, r.stderr
        assert (dict(os.environ), os.getcwd(), signal.getsignal(signal.SIGTERM)) == (
            before[0], str(tmp_path), before[2])
    finally:
        os.chdir(before[1])
    assert any((tmp_path / "r").rglob("*.svg"))           # the option did reach the command
    assert ROOT.is_dir()
