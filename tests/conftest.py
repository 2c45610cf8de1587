"""Shared fixtures: headless pygame, a temporary study folder."""
import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")


HEAVY_FIRST = ("test_study_integrity.py", "test_maneuvers.py", "test_trials.py",
               "test_identification_quality.py", "test_trial_analysis.py",
               "test_weather_adjust.py", "test_report_figures.py", "test_monitor.py",
               "test_log_binding.py", "test_describing_function.py")
"""The files that take longest (measured on a fresh clone, slowest first). ``make test``
deals files to two workers whole (``--dist loadfile``) in collection order; in the
alphabetical order these came last, and one worker ran the tail alone for minutes."""


def pytest_collection_modifyitems(config, items):
    """The longest files first (longest-processing-time-first scheduling); the order
    within a file, and of every other file, is kept."""
    rank = {name: k for k, name in enumerate(HEAVY_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))
