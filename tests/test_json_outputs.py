"""`--json` on the commands that print numbers (issue 18 item 6): `autopilot map` prints
one JSON document with the figures its text output prints (`run --json`:
tests/test_trials.py::test_main_job_runs_headless)."""

from __future__ import annotations

import json
import re

from helpers import run_cli


def test_autopilot_map_json_matches_its_text(tmp_path):
    args = ("autopilot", "map", "--out", str(tmp_path / "m.png"), "--n", "25")
    text = run_cli(*args).stdout
    d = json.loads(run_cli(*args, "--json").stdout)
    J = float(re.search(r"minimum J ([0-9.]+) %", text).group(1))
    assert round(d["minimum"]["J_percent"], 3) == J and d["ship"] == "E10-10"
