"""Attempts of a trial: the current folder ``NN-block-trial`` and the earlier attempts
moved aside beside it, ``NN-block-trial.incomplete-N`` (unfinished: killed, crashed,
aborted at the station) and ``NN-block-trial.superseded-N`` (complete, but made from
a spec the protocol no longer gives; ``--rerun-changed``). N counts attempts of that
trial across both suffixes, so attempt numbers never repeat. Nothing is deleted."""

from __future__ import annotations

import re
from pathlib import Path

__all__ = ["attempt_of", "current_name", "next_attempt_folder", "is_attempt", "attempts_of"]

_SUFFIX = re.compile(r"^(?P<name>.+)\.(?P<why>incomplete|superseded)-(?P<n>\d+)$")


def attempt_of(folder: Path) -> int:
    """0 for a current trial folder, N for an attempt moved aside as ``.*-N``."""
    m = _SUFFIX.match(Path(folder).name)
    return int(m.group("n")) if m else 0


def is_attempt(folder: Path) -> bool:
    return attempt_of(folder) > 0


def current_name(folder: Path) -> str:
    """The trial folder name an attempt belongs to."""
    m = _SUFFIX.match(Path(folder).name)
    return m.group("name") if m else Path(folder).name


def attempts_of(folder: Path) -> list[Path]:
    """The earlier attempts of the trial at ``folder`` moved aside beside it."""
    folder = Path(folder)
    return [p for p in folder.parent.glob(f"{folder.name}.*-*")
            if is_attempt(p) and current_name(p) == folder.name]


def next_attempt_folder(folder: Path, why: str) -> Path:
    """Where ``folder`` goes when moved aside (``why``: incomplete | superseded)."""
    folder = Path(folder)
    taken = [attempt_of(p) for p in attempts_of(folder)]
    return folder.with_name(f"{folder.name}.{why}-{max(taken, default=0) + 1}")
