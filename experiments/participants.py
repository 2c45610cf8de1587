"""Per-participant metadata from the station's participant form, stored once per
participant under the pseudonymous id (``STUDY/PARTICIPANT/participant.json``), never in
trial logs. Every item is optional; what was skipped is recorded as skipped."""

from __future__ import annotations

from pathlib import Path

from shiphandling.specs.identity import folder_part, normalize_participant

from .trial_log import utc_now, write_json_atomic

__all__ = ["FORM_CHOICES", "participant_file", "save_participant", "PARTICIPANT_FILE"]

PARTICIPANT_FILE = "participant.json"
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


def save_participant(study_dir: Path, participant: str, answers: dict) -> Path:
    """Write (or update) the participant's form answers atomically."""
    path = participant_file(study_dir, participant)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_json_atomic(path, {"participant": normalize_participant(participant),
                             "saved_utc": utc_now(),
                             "answers": answers})
    return path
