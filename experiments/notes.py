"""Experimenter notes: what the experimenter saw during a trial ("participant distracted
at 3:20"), typed into the live monitor (ui.monitor) or given with ``monitor --note``.

Notes live beside the trial folder, never in its log files:
``PARTICIPANT/NN-block-trial.notes.jsonl``, one JSON object per line with ``t_s`` (the
trial's simulated time when the note was taken: its last logged row), ``wall_utc``
(ISO 8601) and ``text``. Analysis and reports read them back (``experimenter_notes``)
and mark them on the time histories.
"""

from __future__ import annotations

import json
import math
import os
from datetime import datetime, timezone
from pathlib import Path

__all__ = ["MAX_NOTE_CHARS", "notes_path", "add_note", "read_notes"]

MAX_NOTE_CHARS = 300


def notes_path(trial_folder: Path) -> Path:
    trial_folder = Path(trial_folder)
    return trial_folder.parent / f"{trial_folder.name}.notes.jsonl"


def add_note(trial_folder: Path, text: str, t_s: float) -> dict:
    """Append a note (flushed and fsynced, so a crash keeps it); returns it."""
    text = " ".join(str(text).split())
    if not text:
        raise ValueError("a note needs some text")
    if len(text) > MAX_NOTE_CHARS:
        raise ValueError(f"a note is at most {MAX_NOTE_CHARS} characters, got {len(text)}")
    if not (isinstance(t_s, (int, float)) and math.isfinite(t_s) and t_s >= 0):
        raise ValueError(f"note time must be a simulated time >= 0 s, got {t_s!r}")
    if not Path(trial_folder).is_dir():
        raise ValueError(f"no trial folder {trial_folder}")
    note = {"t_s": round(float(t_s), 3),
            "wall_utc": datetime.now(timezone.utc).isoformat(timespec="seconds"), "text": text}
    with open(notes_path(trial_folder), "a", encoding="utf-8") as f:
        f.write(json.dumps(note) + "\n")
        f.flush()
        os.fsync(f.fileno())
    return note


def read_notes(trial_folder: Path) -> list[dict]:
    """The trial's notes in time order; unreadable lines are skipped."""
    path = notes_path(trial_folder)
    if not path.exists():
        return []
    out = []
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        try:
            d = json.loads(line)
            if isinstance(d, dict) and isinstance(d.get("text"), str) and \
                    isinstance(d.get("t_s"), (int, float)):
                out.append(d)
        except json.JSONDecodeError:
            continue
    return sorted(out, key=lambda d: d["t_s"])
