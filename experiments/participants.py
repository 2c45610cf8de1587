"""Per-participant metadata from the station's participant form, stored once per
participant under the pseudonymous id (``STUDY/PARTICIPANT/participant.json``), never in
trial logs. Every item is optional; what was skipped is recorded as skipped.

The file keeps its history: answering the form again (an experimenter's deliberate
edit at the station) adds a version, ``answers`` holds the current answers and
``history`` every earlier version with its time. A question skipped in the new version
keeps its earlier answer, so skipping never erases what a person said."""

from __future__ import annotations

from pathlib import Path

from shiphandling.specs.identity import folder_part, normalize_participant

from . import kinds
from .trial_log import utc_now, write_json_atomic

__all__ = ["FORM_CHOICES", "participant_file", "save_participant", "read_participant",
           "previous_station_scores", "PARTICIPANT_FILE", "SKIPPED"]

PARTICIPANT_FILE = "participant.json"
SKIPPED = "skipped"
"""The answer of a question the person skipped (the station's widgets use it too)."""
FORM_CHOICES = {
    "age_band": ("Age", ("under 20", "20-29", "30-39", "40-49", "50-59", "60 or over")),
    "sea_experience": ("Experience at sea", ("none", "leisure boating", "professional, "
                       "under 2 years", "professional, 2-10 years", "professional, over 10 years")),
    "handedness": ("Handedness", ("right", "left", "both")),
    "note": ("Anything else you want to tell us (optional)", None),
}
"""Each form item: (question, choices; None for free text)."""


def participant_file(study_dir: Path, participant: str) -> Path:
    """Where the form answers live: beside the trials, under the normalized id (the same
    folder whichever Unicode form or surrounding blanks the id was typed with)."""
    return Path(study_dir) / folder_part(normalize_participant(participant)) / PARTICIPANT_FILE


def read_participant(study_dir: Path, participant: str) -> dict | None:
    """The participant's stored form (None when there is none or it cannot be read)."""
    import json

    try:
        data = json.loads(participant_file(study_dir, participant).read_text("utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and isinstance(data.get("answers"), dict) else None


def save_participant(study_dir: Path, participant: str, answers: dict) -> Path:
    """Write the participant's form answers atomically, as a new version when some are
    stored already (module docstring): the earlier version goes to ``history`` and a
    skipped answer keeps the earlier one."""
    path = participant_file(study_dir, participant)
    path.parent.mkdir(parents=True, exist_ok=True)
    before = read_participant(study_dir, participant)
    history, merged = [], dict(answers)
    if before is not None:
        history = list(before.get("history", [])) + [
            {"saved_utc": before.get("saved_utc"), "answers": before["answers"]}]
        for item, value in before["answers"].items():
            if merged.get(item, SKIPPED) == SKIPPED and value != SKIPPED:
                merged[item] = value
    record = {"participant": normalize_participant(participant), "saved_utc": utc_now(),
              "answers": merged}
    if history:
        record["history"] = history
    write_json_atomic(path, record)
    return path


def previous_station_scores(folders) -> dict[str, dict]:
    """The score the station last showed a participant, per kind of trial, from the
    sidecars of their complete trials (``station_score``), so that the feedback's
    "your previous trial" survives a restart of the station. ``folders`` are the
    participant's trial folders in session order; missing or unreadable ones are
    passed over (they are the trials still to run)."""
    from .trial_log import read_sidecar

    latest: dict[str, dict] = {}
    for folder in folders:
        try:
            meta = read_sidecar(Path(folder))
        except (OSError, ValueError):
            continue
        score = meta.get("station_score") if meta.get("status") == "complete" else None
        if isinstance(score, dict) and isinstance(score.get("value"), (int, float)):
            try:
                latest[kinds.kind_of_meta(meta).name] = score
            except kinds.UnknownKind:          # a kind this process does not know
                continue
    return latest
