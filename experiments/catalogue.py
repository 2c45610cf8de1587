"""The trial catalogue: one SQLite database per study folder indexing every trial.

``STUDY/catalogue.sqlite`` has one row per trial (key = participant/folder) with
participant, block, trial, ship, sea state, status, path and, once analysed, the
summary scores. Several processes may write at once: every write is one
``BEGIN IMMEDIATE`` transaction in WAL mode with a generous busy timeout, so rows
are neither lost nor torn. :meth:`Catalogue.reconcile` re-reads the trial folders,
so the catalogue can always be rebuilt from the logs (they are the truth).
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import pandas as pd

from . import kinds
from .trial_log import SIDECAR, TrialLogError, effective_status, read_sidecar, utc_now

__all__ = ["Catalogue", "CATALOGUE_FILE", "listing", "LIST_COLUMNS"]

CATALOGUE_FILE = "catalogue.sqlite"
LIST_COLUMNS = ("participant", "sequence", "block", "trial", "ship", "sea", "status",
                "n_samples", "path")
"""What ``trials list`` shows of every trial; kinds add theirs (TrialKind.list_columns)."""
_FIELDS = ("key", "study", "participant", "block", "sequence", "trial", "ship", "sea",
           "practice", "status", "path", "start_utc", "end_utc", "n_samples", "kind", "allocator")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS trials (
    key TEXT PRIMARY KEY, study TEXT, participant TEXT, block TEXT, sequence INTEGER,
    trial TEXT, ship TEXT, sea TEXT, practice INTEGER, status TEXT, path TEXT,
    start_utc TEXT, end_utc TEXT, n_samples INTEGER, kind TEXT, allocator TEXT,
    scores_json TEXT, updated_utc TEXT
)"""


def _wanted_columns() -> dict[str, str]:
    """Columns every catalogue must have beyond the base schema: the kinds' scores
    (older catalogues, and catalogues made before a kind was registered, gain them
    when opened)."""
    return {"kind": "TEXT", "allocator": "TEXT", **{c: "REAL" for c in kinds.score_columns()}}


def _retry_locked(fn, seconds: float = 60.0):
    """Call ``fn`` until it stops raising 'database is locked' (or ``seconds`` pass)."""
    import random
    import time

    deadline = time.monotonic() + seconds
    while True:
        try:
            return fn()
        except sqlite3.OperationalError as exc:
            if "locked" not in str(exc) or time.monotonic() > deadline:
                raise
            time.sleep(random.uniform(0.01, 0.05))


class Catalogue:
    """Index of a study folder's trials. Use as a context manager or call close()."""

    def __init__(self, study_dir: Path):
        self.study_dir = Path(study_dir)
        self.study_dir.mkdir(parents=True, exist_ok=True)
        self.path = self.study_dir / CATALOGUE_FILE
        self._db = sqlite3.connect(self.path, timeout=60.0, isolation_level=None)
        self._db.execute("PRAGMA busy_timeout = 60000")
        # switching to WAL needs an exclusive lock and does not wait on the busy
        # handler: two processes creating the catalogue at once may see "locked"
        _retry_locked(lambda: self._db.execute("PRAGMA journal_mode = WAL"))
        _retry_locked(lambda: self._write(_SCHEMA))
        _retry_locked(self._add_missing_columns)

    def _add_missing_columns(self) -> None:
        have = {r[1] for r in self._db.execute("PRAGMA table_info(trials)")}
        for name, sql_type in _wanted_columns().items():
            if name not in have:
                try:
                    self._write(f"ALTER TABLE trials ADD COLUMN {name} {sql_type}")
                except sqlite3.OperationalError as exc:   # another process added it first
                    if "duplicate column" not in str(exc):
                        raise

    def __enter__(self) -> "Catalogue":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self._db.close()

    def _write(self, sql: str, params=()) -> None:
        self._db.execute("BEGIN IMMEDIATE")
        try:
            self._db.execute(sql, params)
            self._db.execute("COMMIT")
        except BaseException:
            self._db.execute("ROLLBACK")
            raise

    def record(self, trial_dir: Path, meta: dict | None = None) -> dict:
        """Insert or update the row of one trial folder from its sidecar."""
        trial_dir = Path(trial_dir)
        meta = read_sidecar(trial_dir) if meta is None else meta
        try:
            spec = kinds.spec_from_meta(meta)
        except (ValueError, KeyError, TypeError) as exc:
            raise TrialLogError(f"{trial_dir / SIDECAR}: the spec cannot be read ({exc})") from None
        row = {
            "key": meta.get("key") or str(trial_dir.relative_to(self.study_dir)),
            "study": spec.study, "participant": spec.participant,
            "block": spec.block, "sequence": spec.sequence, "trial": spec.trial,
            **kinds.kind_of(spec).catalogue_fields(spec),
            "practice": int(bool(spec.practice)),
            "status": effective_status(trial_dir, meta),
            "path": str(trial_dir.resolve().relative_to(self.study_dir.resolve())),
            "start_utc": meta.get("start_utc"), "end_utc": meta.get("end_utc"),
            "n_samples": meta.get("n_samples"), "kind": spec.kind,
        }
        cols = ", ".join(_FIELDS)
        marks = ", ".join("?" for _ in _FIELDS)
        update = ", ".join(f"{c} = excluded.{c}" for c in _FIELDS[1:])
        self._write(
            f"INSERT INTO trials ({cols}, updated_utc) VALUES ({marks}, ?) "
            f"ON CONFLICT(key) DO UPDATE SET {update}, updated_utc = excluded.updated_utc",
            [row[c] for c in _FIELDS] + [utc_now()],
        )
        return row

    def set_scores(self, key: str, scores: dict) -> None:
        """Store analysis scores for a trial (known columns plus the full JSON)."""
        columns = kinds.score_columns()
        values = [scores.get(c) for c in columns]
        sets = ", ".join(f"{c} = ?" for c in columns)
        self._write(f"UPDATE trials SET {sets}, scores_json = ?, updated_utc = ? WHERE key = ?",
                    values + [json.dumps(scores, allow_nan=True), utc_now(), key])

    def reconcile(self) -> list[str]:
        """Record every trial folder below the study; returns folders that failed to read."""
        problems = []
        for sidecar in sorted(self.study_dir.rglob(SIDECAR)):
            try:
                self.record(sidecar.parent)
            except TrialLogError as exc:
                problems.append(str(exc))
        return problems

    def frame(self) -> pd.DataFrame:
        """All rows as a DataFrame, ordered by participant and sequence; the status of
        rows still marked running is refreshed (a dead writer means incomplete)."""
        df = pd.read_sql_query("SELECT * FROM trials ORDER BY participant, sequence", self._db)
        for i in df.index[df["status"] == "running"]:
            folder = self.study_dir / df.at[i, "path"]
            try:
                df.at[i, "status"] = effective_status(folder, read_sidecar(folder))
            except TrialLogError:
                df.at[i, "status"] = "incomplete"
        return df

    def integrity_ok(self) -> bool:
        return self._db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


def listing(study_dir: Path, reconcile: bool = False) -> tuple[list[str], pd.DataFrame, list[str]]:
    """What ``trials list`` shows: (problems, rows, columns). The columns are
    :data:`LIST_COLUMNS` plus the list columns of the default kind and of every kind in
    the study (text columns after ``sea``, scores before ``path``)."""
    study = Path(study_dir)
    if not (study / CATALOGUE_FILE).exists() and not any(study.rglob(SIDECAR)):
        raise ValueError(f"{study} is not a study folder (no {CATALOGUE_FILE}, no trials)")
    with Catalogue(study) as cat:
        problems = cat.reconcile() if reconcile else []
        df = cat.frame()
    present = [kinds.get(kinds.DEFAULT_KIND)] + [
        k for k in kinds.kinds()
        if k.name != kinds.DEFAULT_KIND and "kind" in df and (df["kind"] == k.name).any()]
    cols = list(LIST_COLUMNS)
    for k in present:
        for c in k.list_columns:
            if c in cols:
                continue
            cols.insert(cols.index("path" if c in k.score_columns else "status"), c)
    return problems, df, cols
