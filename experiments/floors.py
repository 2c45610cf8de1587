"""The floors of ``experiments/``, lowest first: a module imports only modules of its own
floor or of a floor below it (deferred imports included; tests/test_layering.py checks
this and that every module has a floor). A new module is placed in a floor here.

- ``foundations``: small tools that know nothing of trials (locks, attempts, checks,
  provenance, notes, progress bars, worker processes, signals, NMEA 0183, the limits grid);
- ``log``: one trial's log and sidecar (trial_log, binding, recorded signals, the
  logged session, the data dictionary);
- ``kinds``: the TrialKind registry and the course-keeping and DP kinds;
- ``study``: protocols, the station's settings, the catalogue of a study folder,
  participants, replay, the monitor's follower;
- ``trial``: the one trial life cycle (lifecycle, trial_run.TrialRun), grouped runs and
  foreign imports;
- ``runs``: what runs or reads many trials (batch, analyze, export, report cache, the
  kind conformance check);
- ``limits``: the batched limits study;
- ``prediction``: participant models carried to other ships on the limits study's
  batched core (prediction, participant_study).
"""

from __future__ import annotations

__all__ = ["FLOORS", "floor_of"]

FLOORS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("foundations", ("attempts", "checks", "locks", "provenance", "notes", "progress",
                     "workers", "held_signals", "group_size", "questionnaires",
                     "export_fields", "adhoc", "floors", "nmea", "nmea.geo", "nmea.sentences",
                     "nmea.talkers", "nmea.output", "nmea.feeds", "limits.grid")),
    ("log", ("binding", "trial_log", "recorded", "session", "data_dictionary")),
    ("kinds", ("kinds", "kinds.base", "kinds.registry", "kinds.course", "kinds.course.kind",
               "kinds.course.batch_run", "kinds.course.replay", "kinds.course.session",
               "kinds.dp", "kinds.dp.kind", "kinds.dp.replay", "kinds.dp.session",
               "kinds.course.model_check")),
    ("study", ("station_settings", "protocol", "catalogue", "participants", "follow",
               "replay")),
    ("trial", ("lifecycle", "trial_run", "grouped", "foreign")),
    ("runs", ("batch", "analyze", "export", "report_cache", "kinds.conformance", "main_job")),
    ("limits", ("limits", "limits.runner", "limits.study")),
    ("prediction", ("prediction", "participant_study")),
)


def floor_of(module: str) -> int | None:
    """The floor (0 = foundations) of ``module`` (``kinds.course.kind`` or
    ``shiphandling.experiments.kinds.course.kind``); None when it has none."""
    name = module.removeprefix("shiphandling.experiments.")
    for level, (_, modules) in enumerate(FLOORS):
        if name in modules:
            return level
    return None
