"""The trial catalogue: an index of a study folder's trial logs in SQLite.

The logs are the truth; ``STUDY/catalogue.sqlite`` is an index of them that can
always be rebuilt (:func:`rebuild`, ``trials reindex``). It has one row per trial
folder, current or an earlier attempt (``key`` = the folder's path in the study,
``trial_key`` = the trial it is an attempt of, ``attempt`` = 0 for the current one, N
for ``.incomplete-N`` / ``.superseded-N``), with participant, block, trial, ship, sea
state, status, fingerprint, any integrity problems, and once analysed, the summary
scores. The life cycle records a trial when it starts (``running``) and when it ends.

Several processes may write at once: every write is one ``BEGIN IMMEDIATE``
transaction in WAL mode with a generous busy timeout, so rows are neither lost nor
torn. A damaged file (not a database, truncated, a directory of that name) gives a
:class:`CatalogueError` naming it; :func:`rebuild` moves it aside and indexes the logs
again. SQLite's WAL does not work over network file systems: put the study folder on
a local disk of the machine that runs the catalogue's writers.
"""

from __future__ import annotations

import json
import os
import random
import sqlite3
import time
from pathlib import Path
from typing import TYPE_CHECKING
from urllib.parse import quote

from . import kinds
from .attempts import attempt_of, current_name
from .binding import identity_problems

if TYPE_CHECKING:
    import pandas as pd

from .trial_log import SIDECAR, TrialLogError, effective_status, read_sidecar, read_trial, utc_now

__all__ = ["Catalogue", "CatalogueError", "CatalogueBusy", "holders_of", "CATALOGUE_FILE", "listing", "LIST_COLUMNS",
           "rebuild", "trial_folders"]

CATALOGUE_FILE = "catalogue.sqlite"
LIST_COLUMNS = ("participant", "sequence", "block", "trial", "attempt", "ship", "sea",
                "status", "n_samples", "problems", "path")
"""What ``trials list`` shows of every trial; kinds add theirs (TrialKind.list_columns)."""
_IDENTITY = ("key", "study", "participant", "block", "sequence", "trial", "ship", "sea",
             "practice", "status", "path", "start_utc", "end_utc", "n_samples", "kind")
_AFTER_KINDS = ("trial_key", "attempt", "fingerprint", "problems", "tlx_raw", "tlx_weighted",
                "handling_rating")


def _fields() -> tuple[str, ...]:
    """The row's columns: identity, the kinds' own columns (TrialKind.catalogue_columns,
    after ``kind`` as before they were the kinds'), attempts, integrity, questionnaires."""
    return (*_IDENTITY, *kinds.catalogue_columns(), *_AFTER_KINDS)


def _schema() -> str:
    own = "".join(f"{c} {t}, " for c, t in kinds.catalogue_columns().items())
    return f"""
CREATE TABLE IF NOT EXISTS trials (
    key TEXT PRIMARY KEY, study TEXT, participant TEXT, block TEXT, sequence INTEGER,
    trial TEXT, ship TEXT, sea TEXT, practice INTEGER, status TEXT, path TEXT,
    start_utc TEXT, end_utc TEXT, n_samples INTEGER, kind TEXT, {own}
    scores_json TEXT, updated_utc TEXT
)"""


class CatalogueError(ValueError):
    """The catalogue file cannot be used (damaged, unreadable); the message names it."""


class CatalogueBusy(CatalogueError):
    """Another process held the catalogue for longer than the bounded wait; it is not
    damaged, and nothing is moved aside (the message names the holders it can see)."""


def busy_wait_s() -> float:
    """How long to wait for a catalogue another process holds (s): 60, or the value of
    ``SHIPHANDLING_CATALOGUE_WAIT_S``."""
    try:
        return max(0.1, float(os.environ.get("SHIPHANDLING_CATALOGUE_WAIT_S", "60")))
    except ValueError:
        return 60.0


def _is_busy(exc: BaseException) -> bool:
    text = str(exc).lower()
    return "locked" in text or "busy" in text


def holders_of(path: Path) -> list[str]:
    """``PID N (command)`` of the processes on this machine that have ``path`` (or its
    -wal/-shm files) open, as far as /proc shows (Linux; empty elsewhere)."""
    names = {str(Path(path).resolve()) + x for x in ("", "-wal", "-shm", "-journal")}
    out = []
    for proc in Path("/proc").glob("[0-9]*"):
        if int(proc.name) == os.getpid():
            continue
        try:
            fds = [os.readlink(fd) for fd in (proc / "fd").iterdir()]
        except OSError:
            continue
        if names & set(fds):
            try:
                cmd = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode(
                    errors="replace").strip()
            except OSError:
                cmd = "?"
            out.append(f"PID {proc.name} ({cmd[:60]})")
    return out


def _wanted_columns() -> dict[str, str]:
    """Columns every catalogue must have beyond the base schema: identity of attempts,
    integrity, and the kinds' scores (older catalogues gain them when opened)."""
    return {"kind": "TEXT", **kinds.catalogue_columns(), "trial_key": "TEXT", "attempt": "INTEGER",
            "fingerprint": "TEXT", "problems": "TEXT", "tlx_raw": "REAL",
            "tlx_weighted": "REAL", "handling_rating": "REAL",
            **{c: "REAL" for c in kinds.score_columns()}}


def _retry_locked(fn, seconds: float = 60.0):
    """Call ``fn`` until it stops raising 'database is locked' (or ``seconds`` pass)."""
    deadline = time.monotonic() + seconds
    while True:
        try:
            return fn()
        except sqlite3.OperationalError as exc:
            if "locked" not in str(exc) or time.monotonic() > deadline:
                raise
            time.sleep(random.uniform(0.01, 0.05))


def questionnaire_fields(meta: dict) -> dict:
    """The catalogue's questionnaire columns from a sidecar's ``questionnaires``."""
    q = meta.get("questionnaires") or {}
    tlx, hq = q.get("tlx") or {}, q.get("handling") or {}
    return {"tlx_raw": tlx.get("raw"), "tlx_weighted": tlx.get("weighted"),
            "handling_rating": hq.get("rating")}


def trial_folders(study_dir: Path) -> list[Path]:
    """Every trial folder (current and earlier attempts) below a study folder."""
    return sorted(p.parent for p in Path(study_dir).rglob(SIDECAR))


class Catalogue:
    """Index of a study folder's trials. Use as a context manager or call close()."""

    def __init__(self, study_dir: Path):
        self.study_dir = Path(study_dir)
        self.path = self.study_dir / CATALOGUE_FILE
        self.read_only = _read_only(self.study_dir, self.path)
        wait = busy_wait_s()
        try:
            if self.read_only:
                # an archived study: nothing writes it, so it is opened as immutable
                # (a WAL database cannot otherwise be read where -shm cannot be made)
                self._db = sqlite3.connect(f"file:{quote(str(self.path.resolve()))}"
                                           "?mode=ro&immutable=1", uri=True,
                                           isolation_level=None)
            else:
                self.study_dir.mkdir(parents=True, exist_ok=True)
                self._db = sqlite3.connect(self.path, timeout=wait, isolation_level=None)
        except (OSError, sqlite3.Error) as exc:
            raise CatalogueError(self._message(exc)) from None
        try:
            if self.read_only:
                ok = self._db.execute("PRAGMA quick_check").fetchone()[0]
                if ok != "ok":
                    raise sqlite3.DatabaseError(f"integrity check: {ok}")
                return
            self._db.execute(f"PRAGMA busy_timeout = {int(wait * 1000)}")
            # switching to WAL needs an exclusive lock and does not wait on the busy
            # handler: two processes creating the catalogue at once may see "locked"
            _retry_locked(lambda: self._db.execute("PRAGMA journal_mode = WAL"), wait)
            ok = _retry_locked(lambda: self._db.execute("PRAGMA quick_check").fetchone()[0],
                               wait)
            if ok != "ok":
                raise sqlite3.DatabaseError(f"integrity check: {ok}")
            _retry_locked(lambda: self._write(_schema()), wait)
            _retry_locked(self._add_missing_columns, wait)
        except sqlite3.Error as exc:
            self._db.close()
            if _is_busy(exc):
                raise CatalogueBusy(self._busy_message(wait)) from None
            raise CatalogueError(self._message(exc)) from None

    def _busy_message(self, wait: float) -> str:
        who = holders_of(self.path)
        return (f"catalogue {str(self.path)!r} is busy: another process held it for the "
                f"{wait:g} s waited ({', '.join(who) if who else 'no holder visible here'}); "
                "it is not damaged and nothing was changed: close that program (a database "
                "browser with unsaved changes?) and run the command again")

    def _message(self, exc) -> str:
        if _is_busy(exc):
            return self._busy_message(busy_wait_s())
        return (f"catalogue {str(self.path)!r} cannot be used ({exc}); the trial logs are "
                f"intact: rebuild the catalogue from them with `trials reindex "
                f"{self.study_dir}`")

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
        if self.read_only:
            raise CatalogueError(f"catalogue {str(self.path)!r} is read-only (the study "
                                 "folder cannot be written): nothing was stored in it")
        self._db.execute("BEGIN IMMEDIATE")
        try:
            self._db.execute(sql, params)
            self._db.execute("COMMIT")
        except BaseException:
            # a Ctrl-C or SIGTERM may land before BEGIN took or after COMMIT: a ROLLBACK
            # then fails, and its error must not replace the interrupt (it was swallowed
            # as a catalogue warning, and the trial went on)
            if self._db.in_transaction:
                try:
                    self._db.execute("ROLLBACK")
                except sqlite3.Error:
                    pass
            raise

    def _guard(self, fn, *args):
        try:
            return _retry_locked(lambda: fn(*args), busy_wait_s())
        except sqlite3.Error as exc:
            if _is_busy(exc):
                raise CatalogueBusy(self._busy_message(busy_wait_s())) from None
            raise CatalogueError(self._message(exc)) from None

    # ---------------------------------------------------------------- rows
    def row_for(self, trial_dir: Path, meta: dict | None = None,
                problems: list[str] | None = None) -> dict:
        """The catalogue row of a trial folder from its sidecar (TrialLogError naming
        the sidecar when its spec cannot be read)."""
        trial_dir = Path(trial_dir)
        meta = read_sidecar(trial_dir) if meta is None else meta
        try:
            spec = kinds.spec_from_meta(meta)
        except (ValueError, KeyError, TypeError) as exc:
            raise TrialLogError(f"{trial_dir / SIDECAR}: the spec cannot be read ({exc})") from None
        path = str(trial_dir.resolve().relative_to(self.study_dir.resolve()))
        return {
            "key": path, "study": spec.study, "participant": spec.participant,
            "block": spec.block, "sequence": spec.sequence, "trial": spec.trial,
            **kinds.catalogue_fields(spec),
            "practice": int(bool(spec.practice)),
            "status": effective_status(trial_dir, meta), "path": path,
            "start_utc": meta.get("start_utc"), "end_utc": meta.get("end_utc"),
            "n_samples": meta.get("n_samples"), "kind": spec.kind,
            "trial_key": str(Path(path).parent / current_name(trial_dir)),
            "attempt": attempt_of(trial_dir), "fingerprint": meta.get("fingerprint"),
            "problems": "; ".join(problems) if problems else None,
            **questionnaire_fields(meta),
        }

    def record(self, trial_dir: Path, meta: dict | None = None, clear_scores: bool = False,
               problems: list[str] | None = None) -> dict:
        """Insert or update the row of one trial folder from its sidecar;
        ``clear_scores`` drops the row's scores (a new attempt starts, or the log just
        ended: scores stored before were of another attempt or of a partial log)."""
        row = self.row_for(trial_dir, meta, problems)
        fields = _fields()
        cols = ", ".join(fields)
        marks = ", ".join("?" for _ in fields)
        update = ", ".join(f"{c} = excluded.{c}" for c in fields[1:])
        if clear_scores:
            update += ", scores_json = NULL, " + ", ".join(f"{c} = NULL"
                                                           for c in kinds.score_columns())
        self._guard(self._write,
                    f"INSERT INTO trials ({cols}, updated_utc) VALUES ({marks}, ?) "
                    f"ON CONFLICT(key) DO UPDATE SET {update}, updated_utc = excluded.updated_utc",
                    [row.get(c) for c in fields] + [utc_now()])
        return row

    def is_current(self, trial_dir: Path, meta: dict) -> bool:
        """Whether the row of ``trial_dir`` says what its sidecar says (status, samples,
        start and end time)."""
        key = str(Path(trial_dir).resolve().relative_to(self.study_dir.resolve()))
        got = self._guard(lambda: self._db.execute(
            "SELECT status, n_samples, start_utc, end_utc FROM trials WHERE key = ?",
            (key,)).fetchone())
        return got is not None and tuple(got) == (
            effective_status(trial_dir, meta), meta.get("n_samples"), meta.get("start_utc"),
            meta.get("end_utc"))

    def set_scores(self, key: str, scores: dict) -> None:
        """Store analysis scores for a trial (known columns plus the full JSON)."""
        columns = kinds.score_columns()
        values = [scores.get(c) for c in columns]
        sets = ", ".join(f"{c} = ?" for c in columns)
        self._guard(self._write,
                    f"UPDATE trials SET {sets}, scores_json = ?, updated_utc = ? WHERE key = ?",
                    values + [json.dumps(scores, allow_nan=True), utc_now(), key])

    def reindex(self) -> tuple[int, list[str]]:
        """Index every trial folder below the study from its log (checking its rows),
        drop rows whose folder is gone; scores of unchanged attempts are kept. Returns
        (folders indexed, problems: one line per folder that could not be read)."""
        problems, seen = [], set()
        for folder in trial_folders(self.study_dir):
            try:
                log = read_trial(folder)
                self.record(folder, log.meta, problems=log.problems)
                seen.add(str(folder.resolve().relative_to(self.study_dir.resolve())))
            except TrialLogError as exc:
                problems.append(str(exc))
        keys = [r[0] for r in self._guard(
            lambda: self._db.execute("SELECT key FROM trials").fetchall())]
        for k in keys:
            if k not in seen and not (self.study_dir / k / SIDECAR).exists():
                self._guard(self._write, "DELETE FROM trials WHERE key = ?", (k,))
        return len(seen), problems

    def reconcile(self) -> list[str]:
        """:meth:`reindex`, returning only the problems (older name)."""
        return self.reindex()[1]

    def scored_keys(self) -> set[str]:
        """The keys of the rows that hold analysis scores."""
        return {r[0] for r in self._guard(lambda: self._db.execute(
            "SELECT key FROM trials WHERE scores_json IS NOT NULL").fetchall())}

    def frame(self) -> "pd.DataFrame":
        """All rows as a DataFrame, ordered by participant, sequence and attempt; the
        status of rows still marked running is refreshed (no live writer: incomplete)."""
        try:
            import pandas as pd

            df = pd.read_sql_query("SELECT * FROM trials ORDER BY participant, sequence, "
                                   "attempt", self._db)
        except (sqlite3.Error, pd.errors.DatabaseError) as exc:
            raise CatalogueError(self._message(exc)) from None
        for i in df.index[df["status"] == "running"]:
            folder = self.study_dir / df.at[i, "path"]
            try:
                df.at[i, "status"] = effective_status(folder, read_sidecar(folder))
            except TrialLogError:
                df.at[i, "status"] = "incomplete"
        return df

    def integrity_ok(self) -> bool:
        return self._db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"


def _read_only(study: Path, path: Path) -> bool:
    """Whether the study cannot be written: its catalogue (or, without one, its folder)
    is not writable, as for an archived study."""
    if path.exists():
        return not (os.access(path, os.W_OK) and os.access(study, os.W_OK))
    return study.is_dir() and not os.access(study, os.W_OK)


def _move_damaged(path: Path) -> Path:
    n = 1
    while path.with_name(f"{path.name}.damaged-{n}").exists():
        n += 1
    target = path.with_name(f"{path.name}.damaged-{n}")
    path.rename(target)
    for extra in ("-wal", "-shm"):
        side = path.with_name(path.name + extra)
        if side.exists():
            side.rename(target.with_name(target.name + extra))
    return target


def rebuild(study_dir: Path) -> dict:
    """Index every log of a study again; a damaged catalogue file (or a directory in
    its place) is moved aside to ``catalogue.sqlite.damaged-N`` first. Returns what
    was done: ``indexed``, ``problems``, ``moved`` (the damaged file's new name) and
    ``reason``."""
    study = Path(study_dir)
    if not study.is_dir():
        raise ValueError(f"{study} is not a folder")
    if _read_only(study, study / CATALOGUE_FILE):
        raise CatalogueError(f"{study} cannot be written (a read-only or archived study): "
                             "its catalogue cannot be rebuilt there; `trials list`, "
                             "`analyze --report ELSEWHERE` and `export --out ELSEWHERE` "
                             "read it as it is")
    moved = reason = None
    try:
        Catalogue(study).close()
    except CatalogueBusy:
        raise                               # busy is not damaged: nothing is moved
    except CatalogueError as exc:
        reason = str(exc).split(" cannot be used (", 1)[-1].split("); the trial logs", 1)[0]
        moved = str(_move_damaged(study / CATALOGUE_FILE))
    with Catalogue(study) as cat:
        indexed, problems = cat.reindex()
    return {"indexed": indexed, "problems": problems, "moved": moved, "reason": reason}


def listing(study_dir: Path, reconcile: bool = False) -> tuple[list[str], "pd.DataFrame", list[str]]:
    """What ``trials list`` shows: (problems, rows, columns). The columns are
    :data:`LIST_COLUMNS` plus the list columns of the default kind and of every kind in
    the study (text columns before ``status``, scores before ``path``)."""
    study = Path(study_dir)
    if not (study / CATALOGUE_FILE).exists() and not any(study.rglob(SIDECAR)):
        raise ValueError(f"{study} is not a study folder (no {CATALOGUE_FILE}, no trials)")
    problems = rebuild(study)["problems"] if reconcile else []
    with Catalogue(study) as cat:
        df = cat.frame()
        if not reconcile:
            df = _with_unindexed(cat, df, problems)
    df = _checked_against_folders(study, df, problems)
    present = [kinds.get(kinds.DEFAULT_KIND)] + [
        k for k in kinds.kinds()
        if k.name != kinds.DEFAULT_KIND and "kind" in df and (df["kind"] == k.name).any()]
    cols = list(LIST_COLUMNS)
    for k in present:
        for c in k.list_columns:
            if c not in cols:
                cols.insert(cols.index("problems" if c in k.score_columns else "status"), c)
    return problems, df, cols


def _checked_against_folders(study: Path, df: "pd.DataFrame",
                             problems: list[str]) -> "pd.DataFrame":
    """Each listed row against its folder as it is now: ``missing`` when the folder is
    gone, ``unreadable`` when its sidecar is garbled; the sidecar's status when the row lags behind it (a kill between finishing a
    log and indexing it: a complete trial is never listed incomplete); the identity
    problems of a folder copied to another participant or a sidecar edited to one
    (experiments.binding), also added to ``problems`` so the command says so."""
    if df.empty:
        return df
    df = df.copy()
    for i in df.index:
        folder = study / df.at[i, "path"]
        if not (folder / SIDECAR).exists():
            df.at[i, "status"] = "missing"
            continue
        try:
            meta = read_sidecar(folder)
        except TrialLogError as exc:     # garbled since it was indexed
            df.at[i, "status"] = "unreadable"
            df.at[i, "problems"] = str(exc)
            problems.append(str(exc))
            continue
        if df.at[i, "status"] in ("running", "incomplete"):
            df.at[i, "status"] = effective_status(folder, meta)
        wrong = identity_problems(folder, meta)
        if wrong:
            df.at[i, "problems"] = "; ".join(wrong)
            problems.extend(f"{folder}: {w}" for w in wrong)
    return df


def _with_unindexed(cat: Catalogue, df: "pd.DataFrame", problems: list[str]) -> "pd.DataFrame":
    """``df`` plus rows, read from their sidecars, for the trial folders the catalogue
    does not hold yet: a run killed between opening a trial and indexing it, folders
    copied in. The catalogue is not written (``--reconcile`` does that); a sidecar
    that cannot be read adds a line to ``problems``."""
    known = set(df["path"])
    rows = []
    for folder in trial_folders(cat.study_dir):
        if str(folder.relative_to(cat.study_dir)) in known:
            continue
        try:
            row = cat.row_for(folder)
        except TrialLogError as exc:
            problems.append(str(exc))
            continue
        if row["path"] not in known:
            rows.append(row)
    if not rows:
        return df
    import pandas as pd

    df = pd.concat([df, pd.DataFrame(rows)], ignore_index=True)
    return df.sort_values(["participant", "sequence", "attempt"], kind="stable",
                          ignore_index=True)
