"""The installed command (issue 18 item 1): `shiphandling` is main.py's CLI, with
`--version` from the package metadata."""

from __future__ import annotations

import subprocess
import sys
from importlib.metadata import version
from pathlib import Path

from helpers import run_cli


def test_version_comes_from_the_package_metadata():
    r = run_cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"shiphandling {version('shiphandling')}"


def test_the_installed_entry_point_runs_the_same_cli(tmp_path):
    exe = Path(sys.executable).parent / "shiphandling"
    assert exe.exists(), "make test installs the package with its console script"
    r = subprocess.run([str(exe), "ships"], capture_output=True, text=True, cwd=tmp_path,
                       timeout=120)
    assert r.returncode == 0 and r.stdout == run_cli("ships").stdout
    bad = subprocess.run([str(exe), "simulate", "--ship", "A10-4"], capture_output=True,
                         text=True, cwd=tmp_path, timeout=120)
    assert bad.returncode == 2 and bad.stderr.startswith("usage: shiphandling")
