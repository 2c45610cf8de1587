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


HEAVY = ("scipy.signal", "scipy.optimize", "scipy.stats", "control", "matplotlib", "pandas",
         "pygame")
"""Libraries a command imports only where it uses them (issue 21 item 5)."""


def _modules_after(argv: list[str], tmp: Path | None = None) -> tuple[int, list[str]]:
    code = ("import sys, io, contextlib\nfrom shiphandling.main import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    rc = main({argv!r})\n"
            f"print(rc, sorted(m for m in {HEAVY!r} if m in sys.modules))\n")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                       cwd=Path(__file__).resolve().parents[1])
    assert r.returncode == 0, r.stderr
    rc, mods = r.stdout.strip().split(" ", 1)
    return int(rc), eval(mods)


def test_the_cli_and_ships_start_without_the_heavy_libraries():
    """Importing the CLI and listing the ships load none of the heavy libraries (issue 21
    item 5: `ships` took 1.4-1.8 s, 1.0 s of it importing python-control)."""
    assert _modules_after(["ships"]) == (0, [])
    assert _modules_after(["ships", "E10-10"]) == (0, [])


def test_a_one_trial_simulate_runs_without_the_heavy_libraries(tmp_path):
    """A headless trial with a tuned McRuer helmsman (theta_c, Tustin) and its log need
    none of them (it took 1.67 s, 1.31 s of it imports; now about 0.5 s)."""
    rc, mods = _modules_after(["simulate", "--ship", "A10-10", "--sea", "heavy", "--duration",
                               "60", "--out", str(tmp_path / "s")])
    assert (rc, mods) == (0, [])
    assert list((tmp_path / "s").rglob("samples.csv"))
