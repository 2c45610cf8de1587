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

from .trial_log import SIDECAR, TrialLogError, effective_status, read_sidecar, utc_now

__all__ = ["Catalogue", "CATALOGUE_FILE", "SCORE_COLUMNS"]

CATALOGUE_FILE = "catalogue.sqlite"
SCORE_COLUMNS = ("rms_heading_deg", "rms_rudder_deg", "theta_c_deg", "crossover_rad_s",
                 "phase_margin_deg", "helmsman_lead_deg", "coherence_mean",
                 # DP trials (analysis.dp_analysis)
                 "rms_position_m", "energy_J", "slew_limit_s", "azimuth_reversals")
_FIELDS = ("key", "study", "participant", "block", "sequence", "trial", "ship", "sea",
           "practice", "status", "path", "start_utc", "end_utc", "n_samples", "kind", "allocator")

_SCHEMA = f"""
CREATE TABLE IF NOT EXISTS trials (
    key TEXT PRIMARY KEY, study TEXT, participant TEXT, block TEXT, sequence INTEGER,
    trial TEXT, ship TEXT, sea TEXT, practice INTEGER, status TEXT, path TEXT,
    start_utc TEXT, end_utc TEXT, n_samples INTEGER, kind TEXT, allocator TEXT,
    {", ".join(f"{c} REAL" for c in SCORE_COLUMNS)},
    scores_json TEXT, updated_utc TEXT
)"""
# columns added after the first release; older catalogues gain them on opening
_ADDED = {"kind": "TEXT", "allocator": "TEXT", "rms_position_m": "REAL", "energy_J": "REAL",
          "slew_limit_s": "REAL", "azimuth_reversals": "REAL"}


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
        for name, sql_type in _ADDED.items():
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
        spec = meta.get("spec", {})
        row = {
            "key": meta.get("key") or str(trial_dir.relative_to(self.study_dir)),
            "study": spec.get("study"), "participant": spec.get("participant"),
            "block": spec.get("block"), "sequence": spec.get("sequence"),
            "trial": spec.get("trial"),
            "ship": (spec.get("ship") or spec.get("vessel") or {}).get("name"),
            "sea": (spec.get("sea") or spec.get("weather") or {}).get("name"),
            "practice": int(bool(spec.get("practice"))),
            "status": effective_status(trial_dir, meta),
            "path": str(trial_dir.resolve().relative_to(self.study_dir.resolve())),
            "start_utc": meta.get("start_utc"), "end_utc": meta.get("end_utc"),
            "n_samples": meta.get("n_samples"), "kind": spec.get("kind", "course"),
            "allocator": meta.get("allocator"),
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
        values = [scores.get(c) for c in SCORE_COLUMNS]
        sets = ", ".join(f"{c} = ?" for c in SCORE_COLUMNS)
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
