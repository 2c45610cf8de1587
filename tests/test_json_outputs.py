"""`--json` on the commands that print numbers (issue 18 item 6): `run` and
`autopilot map` print one JSON document with the figures their text output prints."""

from __future__ import annotations

import json
import re

from helpers import run_cli


def test_run_headless_json_is_one_document_with_trials_and_analyses(tmp_path):
    r = run_cli("run", "--headless", "--participant", "virtual-1", "--out", str(tmp_path / "s"),
                "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)                         # nothing else on stdout
    assert len(d["trials"]) == len(d["analyses"]) == 5
    assert {t["status"] for t in d["trials"]} == {"complete"}
    assert d["report"].endswith("index.html")
    assert all(a["rms_heading_deg"] > 0 for a in d["analyses"])


def test_autopilot_map_json_matches_its_text(tmp_path):
    args = ("autopilot", "map", "--out", str(tmp_path / "m.png"), "--n", "25")
    text = run_cli(*args).stdout
    d = json.loads(run_cli(*args, "--json").stdout)
    J = float(re.search(r"minimum J ([0-9.]+) %", text).group(1))
    assert round(d["minimum"]["J_percent"], 3) == J and d["ship"] == "E10-10"
