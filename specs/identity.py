"""Where a trial sits in a study, shared by every kind of trial spec: its folder, its
key, its fingerprint and the bounds every spec is checked against.

Folder names come from an injective mapping of the names they are built from
(:func:`folder_part`): letters, digits and ``. _ - @`` stay as they are, every other
character is percent-encoded as its UTF-8 bytes (``P/001`` -> ``P%2F001``,
``Jürgen`` -> ``J%C3%BCrgen``), and a leading dot is encoded too (no hidden or
``..`` folders). Two different participant ids therefore never share a folder; the
sidecar also records the id exactly as given, and the life cycle refuses a folder
whose recorded id differs (a case-insensitive file system can still fold ``p1`` and
``P1``).

The fingerprint (:func:`fingerprint`) is a SHA-256 over the canonical JSON of the
spec (everything that determines the trial: ship or vessel, sea or weather, seeds,
dt, operator, timing) and the software version: resume skips a complete trial only
when it matches.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import unicodedata
import zlib
from pathlib import Path
from urllib.parse import quote

__all__ = ["TrialIdentity", "safe_name", "folder_part", "fingerprint", "SpecError",
           "MAX_DURATION_S", "MAX_STEPS", "MIN_DT", "MAX_DT", "MAX_NAME_CHARS", "MAX_PARTICIPANTS",
           "check_participant", "normalize_participant", "check_path_lengths", "NAME_MAX_BYTES",
           "trial_key", "trial_folder", "participant_number"]

MAX_DURATION_S = 6 * 3600.0
"""Longest trial (s): six hours."""
MAX_STEPS = 1_000_000
"""Most samples in one trial (about 14 h at 20 Hz; a log of about 250 MB)."""
MIN_DT, MAX_DT = 0.001, 1.0
"""Time-step bounds (s)."""
MAX_NAME_CHARS = 64
"""Longest participant id, block or trial name."""
MAX_PARTICIPANTS = 10_000
"""Most virtual participants in one batch."""

_SAFE = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-@"


class SpecError(ValueError):
    """A trial spec field is out of range (the message names the field and the bound)."""


def safe_name(text: str) -> str:
    """The lossy folder-safe form older versions used (letters, digits, . _ - kept);
    kept for reading their folder names. New folders use :func:`folder_part`."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("_") or "trial"


def folder_part(text: str) -> str:
    """An injective, readable folder-name form of ``text`` (module docstring)."""
    out = quote(text, safe=_SAFE)
    return "%2E" + out[1:] if out.startswith(".") else out


def trial_key(participant: str, sequence: int, block: str, trial: str) -> str:
    """A trial's key in its study (``TrialSpec.key``): participant folder / trial folder,
    from the identity fields alone (a failed trial's row joins the catalogue by it)."""
    return f"{folder_part(participant)}/{int(sequence):02d}-{folder_part(block)}-{folder_part(trial)}"


def trial_folder(study_dir, spec) -> Path:
    """Where ``spec``'s log lives in a study folder (its key below the folder)."""
    return Path(study_dir) / spec.key


def participant_number(participant: str) -> int:
    """Integer in the id (P007 -> 7), or CRC32 of the id when it has no digits: what
    per-participant orders, seeds and virtual helmsmen are drawn by."""
    digits = re.findall(r"\d+", participant)
    return int(digits[-1]) if digits else zlib.crc32(participant.encode())


def normalize_participant(participant):
    """A participant id as it is stored: Unicode NFC, without surrounding blanks, so
    that ``Jürgen`` typed composed or decomposed, or ``P001 `` with a trailing blank, is
    one participant (anything not a string is returned as it is, for
    :func:`check_participant` to refuse)."""
    if not isinstance(participant, str):
        return participant
    return unicodedata.normalize("NFC", participant).strip()


def check_participant(participant) -> str:
    """A participant id: a non-empty string of printable characters, at most
    :data:`MAX_NAME_CHARS` long, not only blanks, and already normalized
    (:func:`normalize_participant`; the entry points normalize what is typed)."""
    if not isinstance(participant, str) or not participant.strip():
        raise SpecError(f"participant id must be a non-empty string, got {participant!r}")
    if len(participant) > MAX_NAME_CHARS or not participant.isprintable():
        raise SpecError(f"participant id must be at most {MAX_NAME_CHARS} printable "
                        f"characters, got {participant!r}")
    if participant != normalize_participant(participant):
        raise SpecError(f"participant id {participant!r} has surrounding blanks or is not "
                        f"in Unicode NFC; the same person is {normalize_participant(participant)!r}")
    return participant


NAME_MAX_BYTES = 255
"""Longest file or folder name most file systems take (bytes)."""


def check_path_lengths(study_dir, keys) -> None:
    """SpecError naming the first trial whose folder name, or whole path, is too long
    for the file system (checked before anything runs, not when the trial opens)."""
    import os

    try:
        path_max = os.pathconf(str(study_dir) if os.path.isdir(study_dir) else ".",
                               "PC_PATH_MAX")
    except (OSError, ValueError):
        path_max = 4096
    for key in keys:
        for part in key.split("/"):
            if len(part.encode()) + len(".incomplete-99") > NAME_MAX_BYTES:
                raise SpecError(f"trial {key!r}: its folder name {part[:40]!r}... is "
                                f"{len(part.encode())} bytes, and a file system takes "
                                f"{NAME_MAX_BYTES - len('.incomplete-99')} with room for an "
                                "attempt suffix; use shorter participant, block or trial names")
        full = len(os.fsencode(os.path.abspath(os.path.join(str(study_dir), key)))) + 40
        if full > path_max:
            raise SpecError(f"trial {key!r}: its path in {str(study_dir)!r} would be {full} "
                            f"bytes, over the file system's {path_max}; use a shorter --out")


def fingerprint(spec_dict: dict, software_version: str) -> str:
    """SHA-256 (hex) of the canonical JSON of a spec's ``to_dict()`` and the version."""
    text = json.dumps({"spec": spec_dict, "software_version": software_version},
                      sort_keys=True, separators=(",", ":"), allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


class TrialIdentity:
    """Mixin of the trial specs (fields ``participant``, ``block``, ``sequence``,
    ``trial``, ``duration_s``, ``run_in_s``, ``dt``): validation, step count, folder
    name and study key."""

    def check_identity(self) -> None:
        """SpecError unless the timing and names are in range (call from __post_init__)."""
        check_participant(self.participant)
        for name in ("block", "trial", "study"):
            v = getattr(self, name)
            if not isinstance(v, str) or not v or len(v) > MAX_NAME_CHARS * 2:
                raise SpecError(f"{name} must be a non-empty name of at most "
                                f"{MAX_NAME_CHARS * 2} characters, got {v!r}")
        if isinstance(self.sequence, bool) or not isinstance(self.sequence, int) \
                or self.sequence < 1:
            raise SpecError(f"sequence must be a whole number >= 1, got {self.sequence!r}")
        if not (_finite(self.dt) and MIN_DT <= self.dt <= MAX_DT):
            raise SpecError(f"dt must be between {MIN_DT:g} and {MAX_DT:g} s, got {self.dt!r}")
        if not (_finite(self.duration_s) and 0 < self.duration_s <= MAX_DURATION_S):
            raise SpecError(f"duration_s must be > 0 and at most {MAX_DURATION_S:g} s "
                            f"({MAX_DURATION_S / 3600:g} h), got {self.duration_s!r}")
        if not (_finite(self.run_in_s) and 0 <= self.run_in_s < self.duration_s):
            raise SpecError(f"run_in_s must be >= 0 and shorter than duration_s "
                            f"({self.duration_s:g} s), got {self.run_in_s!r}")
        if self.n_steps > MAX_STEPS:
            raise SpecError(f"duration_s / dt = {self.duration_s:g} / {self.dt:g} = "
                            f"{self.n_steps} steps; at most {MAX_STEPS} are allowed")
        if self.n_steps < 1:
            raise SpecError(f"duration_s ({self.duration_s:g} s) is shorter than one step "
                            f"(dt {self.dt:g} s)")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise SpecError(f"seed must be a whole number >= 0, got {self.seed!r}")

    @property
    def n_steps(self) -> int:
        return int(round(self.duration_s / self.dt))

    @property
    def folder_name(self) -> str:
        return f"{self.sequence:02d}-{folder_part(self.block)}-{folder_part(self.trial)}"

    @property
    def participant_folder(self) -> str:
        return folder_part(self.participant)

    @property
    def key(self) -> str:
        """Unique within a study: participant folder / trial folder (:func:`trial_key`)."""
        return f"{self.participant_folder}/{self.folder_name}"
