"""Reports that redraw only what changed (issue 33 item 6).

``analyze --report DIR`` keeps, for every trial page it draws, the trial's analysis in
``DIR/.cache/<page folder>.pickle`` with a stamp: a hash of what the page is drawn from,

- the trial's files as they are on disk (``trial.json``, ``samples.csv`` and its notes:
  name, size and modification time),
- the analysis options (``--method``, ``--segment-s``, ``--include-flagged``, ...),
- the figure format and resolution (``--figure-format``, ``--dpi``),
- the code: the package version and a hash of every source file of the package (a
  checkout edited between two runs redraws everything).

On the next run a trial whose stamp matches and whose page is still there is neither
analysed nor drawn again: its cached analysis joins the others for the study page,
which is always drawn anew. ``--redraw`` ignores the cache. A cache entry that cannot
be read (damaged, written by another Python) counts as absent.

The analysis is stored without its per-sample frame and spectra (what only its own
page draws), about a quarter of its size; the study page and the terminal summary are
drawn from the rest (tests/test_report_cache.py checks that the study page and its
tables are the same byte for byte as a full redraw).
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import pickle
from dataclasses import replace
from pathlib import Path

from .notes import notes_path
from .trial_log import SAMPLES, SIDECAR, software_version

__all__ = ["CACHE_FOLDER", "code_fingerprint", "trial_stamp", "ReportCache"]

CACHE_FOLDER = ".cache"
_FIGURE_ENV = ("SHIPHANDLING_FIGURE_FORMAT", "SHIPHANDLING_FIGURE_DPI")


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """A hash of the package's version and every one of its source files."""
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256(software_version().encode())
    files = []
    for top, dirs, names in os.walk(root):
        dirs[:] = sorted(d for d in dirs if not d.startswith(".") and d not in _NOT_CODE)
        files += [Path(top) / n for n in names if n.endswith(".py")]
    for path in sorted(files):
        h.update(str(path.relative_to(root)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


_NOT_CODE = {"build", "tests", "docs", "examples", "benchmarks", "runs", "__pycache__",
             "node_modules"}
"""Folders of a checkout that hold no code the report is drawn by."""


def _file_state(path: Path) -> list:
    try:
        st = path.stat()
    except OSError:
        return [path.name, None]
    return [path.name, st.st_size, st.st_mtime_ns]


def trial_stamp(folder: Path, options) -> str:
    """The stamp of a trial's page: its files, the analysis options, the figure
    settings and the code (module docstring)."""
    folder = Path(folder)
    parts = {"files": [_file_state(folder / SIDECAR), _file_state(folder / SAMPLES),
                       _file_state(notes_path(folder))],
             "options": options.to_dict() if hasattr(options, "to_dict") else repr(options),
             "figures": [os.environ.get(k, "") for k in _FIGURE_ENV],
             "code": code_fingerprint()}
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()


class ReportCache:
    """The cached analyses of one report folder."""

    def __init__(self, report_dir: Path, enabled: bool = True):
        self.folder = Path(report_dir) / CACHE_FOLDER
        self.enabled = enabled

    def _path(self, page_folder: Path) -> Path:
        return self.folder / f"{Path(page_folder).name}.pickle"

    def load(self, page_folder: Path, stamp: str):
        """(analysis, the log's integrity problems) cached for the page at
        ``page_folder`` under ``stamp``, or None (no entry, another stamp, the page gone,
        or an entry that cannot be read)."""
        if not self.enabled or not (Path(page_folder) / "index.html").exists():
            return None
        try:
            with open(self._path(page_folder), "rb") as f:
                got, analysis, problems = pickle.load(f)
        except Exception:          # absent, damaged, or from another version of Python
            return None
        return (analysis, list(problems)) if got == stamp else None

    def store(self, page_folder: Path, stamp: str, analysis, problems=()) -> None:
        """Keep ``analysis`` (and its log's integrity ``problems``) for the page at
        ``page_folder``, written whole or not at all (a temporary file renamed into
        place)."""
        if not self.enabled:
            return
        slim = analysis
        for name in ("frame", "spectra"):
            if getattr(slim, name, None) is not None:
                slim = replace(slim, **{name: None})
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self._path(page_folder)
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        with open(tmp, "wb") as f:
            pickle.dump((stamp, slim, list(problems)), f, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
