"""Shared fixtures: headless pygame, the default study run once per session, and the order
in which `make test` deals the files to its two workers (longest first)."""
import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")

import fcntl  # noqa: E402
import json  # noqa: E402
import shutil  # noqa: E402

import pytest  # noqa: E402

FILE_SECONDS = {
    "test_identification_quality.py": 130, "test_participant_prediction.py": 115,
    "test_study_integrity.py": 85, "test_maneuvers.py": 75, "test_report_cache.py": 75,
    "test_weather_adjust.py": 70, "test_limits_study.py": 55, "test_trials.py": 50,
    "test_trial_analysis.py": 50, "test_study_statistics.py": 25,
    "test_report_figures.py": 20, "test_autopilot.py": 20, "test_foreign_simulator.py": 35,
}
"""Seconds each of the longest files took on 2 idle cores (``--durations``), a
scheduling hint only: ``make test`` deals whole files to two workers
(``--dist loadfile --no-loadscope-reorder``) longest first, so that no long file is
left to run alone at the end (10.6 min before, README, Testing). A stale figure
costs balance, never a result."""


def pytest_collection_modifyitems(session, config, items):
    """Longest files first (FILE_SECONDS), the rest in their usual order."""
    items.sort(key=lambda item: -FILE_SECONDS.get(item.path.name, 0))


@pytest.fixture(scope="session")
def default_study_run(tmp_path_factory, request):
    """(folder, stdout) of ``main.py run --headless``, the default study, run once for
    the whole session: the workers share it through their common temporary folder,
    the first to ask runs it while the other waits on a lock. Tests that change a
    study use :func:`default_study_copy`."""
    from helpers import run_cli

    root = tmp_path_factory.getbasetemp()
    if hasattr(request.config, "workerinput"):      # a pytest-xdist worker
        root = root.parent
    folder, result = root / "default-study", root / "default-study.json"
    with open(root / "default-study.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not result.exists():
            shutil.rmtree(folder, ignore_errors=True)
            p = run_cli("run", "--headless", "--out", folder)
            result.write_text(json.dumps({"returncode": p.returncode, "stdout": p.stdout,
                                          "stderr": p.stderr}))
    p = json.loads(result.read_text())
    assert p["returncode"] == 0, p["stderr"]
    return folder, p["stdout"]


@pytest.fixture(scope="module")
def default_study_copy(default_study_run, tmp_path_factory):
    """(folder, stdout): a copy of the session's default study this module may change."""
    folder, stdout = default_study_run
    copy = tmp_path_factory.mktemp("default") / "default"
    shutil.copytree(folder, copy)
    return copy, stdout
