"""Crash-safe trial logs: one folder per trial with ``samples.csv`` and ``trial.json``.

Layout of a trial folder::

    trial.json          sidecar: everything needed to reproduce the trial, and its status
    samples.csv.part    samples while the trial runs (appended, fsynced >= every 0.5 s)
    samples.csv         the same file after finalising (renamed atomically)

Each kind of trial has its own column set (experiments.kinds.*), recorded in the
sidecar's ``columns`` and checked against the CSV header on reading. ``event`` is
the one text column; every other column is a number, written with ``repr`` so that
it reads back bit for bit.

Row k of the CSV is the state at t_k = k dt and the inputs held over [t_k, t_k+1).
``event`` holds tokens such as ``pause``, ``resume``, ``device_lost``,
``device_restored`` (``|``-separated) on the row where they happened; ``wall_s`` is
wall-clock seconds since the trial started (NaN for headless runs, which keeps their
logs bit-identical).

Sidecar format 3 (this version) adds ``environment`` (what made the log:
experiments.provenance). Format 2 writes dt once, in ``spec``; format 1 also had a
top-level ``dt`` and its course-keeping ``spec.operator`` was the protocol table. All
three read.

Status in the sidecar: ``running`` while writing, then ``complete`` or
``aborted``. A reader that finds ``running`` but no live writer reports
``incomplete``. Sidecar writes are atomic (temporary file, fsync, rename).
"""

from __future__ import annotations

import hashlib
import io
import json
import math
import os
import socket
import sys
import threading
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .binding import binding_problems, checksum_later, wants_checksum
from .locks import is_locked, lock_path
from .provenance import environment

if TYPE_CHECKING:
    import pandas as pd

__all__ = [
    "TrialLogError",
    "TrialLogWriter",
    "TrialLog",
    "read_trial",
    "read_sidecar",
    "write_json_atomic",
    "SIDECAR",
    "SAMPLES",
    "integrity_problems",
    "format_block",
    "writer_may_live",
    "process_identity",
]

SIDECAR = "trial.json"
SAMPLES = "samples.csv"
PART = SAMPLES + ".part"
FORMAT_VERSION = 3
def _exact_floats() -> dict:
    """pandas >= 3 parses repr() floats exactly by default (and deprecates the option);
    older pandas needs the round-trip parser for bit-exact reads. (pandas is imported
    where logs are read, not by writers: a trial starts without it.)"""
    import pandas as pd

    return {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}


class TrialLogError(ValueError):
    """A trial log is missing, corrupt, truncated beyond repair, or unwritable."""


def software_version() -> str:
    """The installed package version, recorded in every sidecar."""
    from importlib import metadata

    try:
        return metadata.version("shiphandling")
    except metadata.PackageNotFoundError:
        return "unknown"


def utc_now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="milliseconds")


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def write_json_atomic(path: Path, obj: dict) -> None:
    """Write JSON to ``path`` atomically: temporary file, fsync, rename, fsync dir."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(obj, fh, indent=2, allow_nan=True)
        fh.write("\n")
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    _fsync_dir(path.parent)


def _fmt(v) -> str:
    if isinstance(v, str):
        return v
    return repr(float(v))


REPR_BAND = (1e-4, 1e9)
"""Where pyarrow's shortest round-trip formatting of a non-integral float64 writes what
Python's ``repr`` writes (the same digits; positional notation on both sides). Outside
it - and for integral values (repr adds ``.0``), NaN and infinities - the formats
differ, and :func:`float_strings` uses ``repr``."""


def float_strings(values):
    """``repr(float(v))`` of every value, as an Arrow string array: formatted by Arrow
    (C++, about 5x faster than ``repr``) inside :data:`REPR_BAND`, by ``repr`` for the
    rest (checked against ``repr`` in tests/test_trial_log.py)."""
    import pyarrow as pa
    import pyarrow.compute as pc

    x = np.ascontiguousarray(values, dtype=float)
    a = np.abs(x)
    with np.errstate(invalid="ignore"):
        odd = ~((a >= REPR_BAND[0]) & (a < REPR_BAND[1])) | (x == np.floor(x))
    out = pc.cast(pa.array(x), pa.string())
    where = np.flatnonzero(odd)
    if where.size:
        fixed = pa.array([repr(v) for v in x[where].tolist()], pa.string())
        out = pc.replace_with_mask(out, pa.array(odd), fixed)
    return out


def format_block(columns: list) -> tuple[str, int]:
    """CSV lines (each ending in a newline) of columns given as 1-D arrays, constant
    strings or Arrow string arrays already formatted (:func:`float_strings`), every
    number written as ``repr(float(v))``, and the number of rows: the bytes
    :meth:`TrialLogWriter.write_row` writes row by row."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    n = max((len(c) for c in columns if not isinstance(c, str)), default=0)
    if not n:
        return "", 0
    arrays = []
    for c in columns:
        if isinstance(c, str):
            arrays.append(pa.array([c] * n, pa.string()))
            continue
        if len(c) != n:
            raise ValueError(f"every column of a block needs {n} values, got {len(c)}")
        arrays.append(c if isinstance(c, pa.Array) else float_strings(c))
    sink = io.BytesIO()
    pacsv.write_csv(pa.table(arrays, names=[f"c{i}" for i in range(len(arrays))]), sink,
                    pacsv.WriteOptions(include_header=False, quoting_style="none"))
    return sink.getvalue().decode("ascii"), n


BULK_ROWS = 256
"""Queued rows from which a sync formats them column by column (when Arrow is loaded)."""


def format_rows(rows: list, bulk: bool | None = None) -> str:
    """The CSV lines of rows of values (as :meth:`TrialLogWriter.write_row` takes them):
    ``",".join(_fmt(v))`` per row, or (``bulk``) the same bytes formatted column by
    column by Arrow (:func:`format_block`), about 3x faster for thousands of rows.
    ``bulk=None``: in bulk from :data:`BULK_ROWS` rows when pyarrow is already imported
    (a batch process), never importing it (0.2-0.4 s) for one trial."""
    if bulk is None:
        bulk = len(rows) >= BULK_ROWS and "pyarrow" in sys.modules
    if not bulk:
        return "".join(",".join(_fmt(v) for v in r) + "\n" for r in rows)
    import pyarrow as pa

    columns = []
    for values in zip(*rows):
        if all(issubclass(t, _NUMBERS) for t in set(map(type, values))):
            columns.append(np.array(values, dtype=float))
        else:               # strings, and anything else as _fmt takes it (or refuses it)
            columns.append(pa.array([_fmt(v) for v in values], pa.string()))
    return format_block(columns)[0]


_NUMBERS = (float, int, np.floating, np.integer)


def _pending_text(items: list) -> str:
    """Queued rows (tuples) and blocks (text) in order, as CSV lines."""
    out, rows = [], []
    for item in items:
        if isinstance(item, tuple):
            rows.append(item)
            continue
        if rows:
            out.append(format_rows(rows))
            rows = []
        out.append(item)
    if rows:
        out.append(format_rows(rows))
    return "".join(out)


class TrialLogWriter:
    """Append samples to a trial folder, crash-safe.

    Parameters
    ----------
    folder : Path
        The trial folder; created. An existing ``samples.csv`` there is refused.
    metadata : dict
        Sidecar content (spec, ship, seeds, participant, ...); ``status``,
        ``start_utc``, ``pid``, ``host``, ``format_version`` and ``environment``
        (experiments.provenance: versions, platform, CPU, BLAS, git commit) are added.
    sync_interval_s : float
        Longest wall-clock time between fsyncs of the samples file.
    clock : callable
        Monotonic clock for the sync interval (injectable for tests).
    columns : tuple of str
        The CSV columns, ``t_s`` first; one must be ``event``.
    dt : float
        The trial's time step (s), for the time of events after the last sample.
    background : bool
        Write and fsync from a thread of its own (the station: no disk I/O on the frame
        loop's thread). Rows are handed over in memory; the thread writes what it has and
        fsyncs at least every ``sync_interval_s``, so the crash-safety rule is the same:
        a ``kill -9`` loses at most about that much.
    """

    def __init__(self, folder: Path, metadata: dict, sync_interval_s: float = 0.5,
                 clock=time.monotonic, columns: tuple[str, ...] = ("t_s", "event"),
                 dt: float = 0.0, background: bool = False):
        if "event" not in columns:
            raise ValueError("a trial log needs an 'event' column")
        self.dt = dt
        self.background = background
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._failure: BaseException | None = None
        self.columns = tuple(columns)
        self._event_at = self.columns.index("event")
        self.folder = Path(folder)
        self.meta = dict(metadata)
        self.sync_interval_s = sync_interval_s
        self.clock = clock
        self._fh = None
        self._sha = hashlib.sha256()
        self._first_t: float | None = None
        self._last_t: float | None = None
        self._folder_id: tuple[int, int] | None = None
        self._pending: list[tuple] = []      # (row or block text, rows, first t, last t)
        self._synced_rows = 0
        self._syncer = None
        self._events: list[str] = []
        self.closed = False

    @property
    def started(self) -> bool:
        """Whether :meth:`open` got as far as creating the samples file (so that
        :meth:`close` can finalise it, also after an interrupted open)."""
        return self._fh is not None

    # ---------------------------------------------------------------- lifecycle
    def open(self) -> "TrialLogWriter":
        """Create the folder, write the sidecar (status running) and the CSV header.
        Fails fast (TrialLogError) on an unwritable path or an existing log."""
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            if (self.folder / SAMPLES).exists():
                raise TrialLogError(f"{self.folder}: a finished log is already there")
            self.meta.update(status="running", start_utc=utc_now(), pid=os.getpid(),
                             host=socket.gethostname(), format_version=FORMAT_VERSION,
                             columns=list(self.columns), environment=environment(),
                             **process_identity())
            # the header first: a folder with a sidecar always has its samples file,
            # whenever the writer is killed
            self._fh = open(self.folder / PART, "w", encoding="utf-8", newline="\n")
            self._write_text(",".join(self.columns) + "\n")
            self._folder_id = _inode(self.folder)
            _OPEN_HERE.add(str(self.folder.resolve()))
            self._sync()
            write_json_atomic(self.folder / SIDECAR, self.meta)
        except OSError as exc:
            raise TrialLogError(f"cannot write trial log in {str(self.folder)!r}: {exc}") from None
        if self.background:
            self._thread = threading.Thread(target=self._sync_loop, name="trial-log-writer",
                                            daemon=True)
            self._thread.start()
        return self

    def _sync_loop(self) -> None:
        while not self._stop.wait(self.sync_interval_s / 2):
            try:
                self._sync()
            except OSError as exc:       # reported by close(); the frame loop goes on
                self._failure = exc
                return

    def __enter__(self) -> "TrialLogWriter":
        return self.open() if self._fh is None else self

    def __exit__(self, exc_type, exc, tb) -> None:
        if not self.closed:
            self.close("aborted" if exc_type else "complete",
                       error=f"{exc_type.__name__}: {exc}" if exc_type else None)

    # ------------------------------------------------------------------ writing
    def event(self, token: str, wall_s: float | None = None) -> None:
        """Attach an event token to the next sample row, and to the sidecar's list with
        the row's simulated time and ``wall_s`` (wall-clock s since the trial started)."""
        if not token.replace("_", "").isalnum():
            raise ValueError(f"event token must be alphanumeric/underscore, got {token!r}")
        self._events.append((token, wall_s))

    def write_row(self, row) -> None:
        """One sample of any kind: values in ``columns`` order (``t_s`` first); the
        ``event`` value is replaced by the pending event tokens."""
        if len(row) != len(self.columns):
            raise ValueError(f"a row needs {len(self.columns)} values, got {len(row)}")
        row = list(row)
        row[self._event_at] = "|".join(e for e, _ in self._events)
        if self._events:
            self._record_events(row[0])
        # numbers as _fmt takes them (a bad value raises here, at its writer, as it did when
        # rows were formatted here); formatted with their neighbours at the next sync
        row = tuple(v if isinstance(v, str) else float(v) for v in row)
        with self._lock:        # one append: an interrupt cannot leave a row half-counted
            self._pending.append((row, 1, row[0], row[0]))
        if not self.background and self.clock() - self._last_sync >= self.sync_interval_s:
            self._sync()

    def write_block(self, columns: list) -> None:
        """Many samples at once, formatted as :meth:`write_row` formats each (``repr``
        of every number), in one write: ``columns`` holds one entry per column, a 1-D
        array of its values or a string repeated on every row (the event column must be
        a string; pending events go with row-by-row writing only). The rows reach the
        disk when the log is closed (or at the next sync)."""
        if len(columns) != len(self.columns):
            raise ValueError(f"a block needs {len(self.columns)} columns, got {len(columns)}")
        if self._events:
            raise ValueError("events are pending: write their rows with write_row")
        if not isinstance(columns[self._event_at], str):
            raise ValueError("the event column of a block must be one string")
        text, n = format_block(columns)
        if n:
            t = np.asarray(columns[0], dtype=float)
            with self._lock:
                self._pending.append((text, n, float(t[0]), float(t[-1])))

    def _record_events(self, t_s: float) -> None:
        self.meta.setdefault("events", []).extend(
            {"t_s": t_s, "event": e, **({} if w is None else {"wall_s": w})}
            for e, w in self._events)
        self._events = []

    def _track_time(self, first: float, last: float) -> None:
        if self._first_t is None:
            self._first_t = float(first)
        self._last_t = float(last)

    def _write_text(self, text: str) -> None:
        """Every byte of samples.csv goes through here, so the checksum is of the file."""
        self._fh.write(text)
        self._sha.update(text.encode("utf-8"))

    @property
    def n_samples(self) -> int:
        """Rows written or queued."""
        return self._synced_rows + sum(p[1] for p in self._pending)

    def _sync(self) -> None:
        """Write, hash, count and fsync the queued rows. On the main thread this runs on
        a thread of its own and is waited for: Ctrl-C, SIGTERM and SIGHUP raise only in
        the main thread, so they can no longer land between writing rows and counting or
        hashing them (a log whose n_samples, times or checksum disagreed with its rows,
        seen under load); the next sync (close's) waits for one in flight."""
        if threading.current_thread() is not threading.main_thread():
            return self._sync_now()
        if self._syncer is None:
            from concurrent.futures import ThreadPoolExecutor

            self._syncer = ThreadPoolExecutor(1, thread_name_prefix="trial-log-sync")
        self._syncer.submit(self._sync_now).result()

    def _sync_now(self) -> None:
        with self._lock:
            pending, self._pending = self._pending, []
        if pending:
            self._write_text(_pending_text([p[0] for p in pending]))
            self._synced_rows += sum(p[1] for p in pending)
            self._track_time(pending[0][2], pending[-1][3])
        self._fh.flush()
        os.fsync(self._fh.fileno())
        self._last_sync = self.clock()

    def close(self, status: str = "complete", **extra) -> dict:
        """Flush and finalise: rename the samples file, then write the sidecar with
        ``status`` ('complete' or 'aborted') and ``extra`` fields. Returns the sidecar."""
        if status not in ("complete", "aborted"):
            raise ValueError(f"status must be 'complete' or 'aborted', got {status!r}")
        if self.closed:
            return self.meta
        if self._events:   # events after the last sample (e.g. an abort) live in the sidecar
            self._record_events(self.n_samples * self.dt)
        if self._thread is not None:
            self._stop.set()
            self._thread.join()
            self._thread = None
        if self._failure is not None:
            raise TrialLogError(f"cannot write trial log in {str(self.folder)!r}: "
                                f"{self._failure}")
        self._sync()
        if self._syncer is not None:
            self._syncer.shutdown(wait=True)
            self._syncer = None
        self._fh.close()
        _OPEN_HERE.discard(str(self.folder.resolve()))
        if _inode(self.folder) != self._folder_id:
            self.closed = True
            raise TrialLogError(
                f"{self.folder}: the trial folder was moved or replaced while this process "
                f"wrote it (its lock file deleted?); the samples written here stay in the "
                f"moved folder as {PART}, and nothing was marked {status}")
        os.replace(self.folder / PART, self.folder / SAMPLES)
        _fsync_dir(self.folder)
        self.meta.update({k: v for k, v in extra.items() if v is not None})
        self.meta.update(status=status, n_samples=self.n_samples, end_utc=utc_now(),
                         samples_sha256=self._sha.hexdigest(), first_t_s=self._first_t,
                         last_t_s=self._last_t)
        write_json_atomic(self.folder / SIDECAR, self.meta)
        self.closed = True
        return self.meta


# --------------------------------------------------------------------- reading
@dataclass
class TrialLog:
    """A trial read back: samples, sidecar, status and what the reader had to repair."""

    folder: Path
    frame: "pd.DataFrame"
    meta: dict
    status: str
    warnings: list[str] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    """Rows that contradict the sidecar (a complete log cut short, a repeated row), and
    the binding problems below."""
    unbound: list[str] = field(default_factory=list)
    """The log is not bound to its sidecar, folder or person (experiments.binding): a
    swapped samples file, an edited spec, a folder copied to another participant.
    Readers refuse such a log for analysis and say how to fix it."""


def _pid_alive(pid) -> bool:
    try:
        os.kill(int(pid), 0)
    except (OSError, ValueError, TypeError):
        return False
    return True


_OPEN_HERE: set[str] = set()
"""Trial folders this process has open for writing (a sidecar of ours saying running)."""

FRESH_S = 10.0
"""A log written from another host whose samples changed this recently may still have a
live writer (it fsyncs at least every 0.5 s while it runs)."""


def _inode(path: Path) -> tuple[int, int] | None:
    try:
        st = os.stat(path)
    except OSError:
        return None
    return st.st_dev, st.st_ino


def _boot_id() -> str | None:
    try:
        with open("/proc/sys/kernel/random/boot_id", encoding="ascii") as fh:
            return fh.read().strip()
    except OSError:
        return None


def _pid_start(pid) -> int | None:
    """When process ``pid`` started (clock ticks since boot; Linux), to tell it from a
    later process that reused its number."""
    try:
        with open(f"/proc/{int(pid)}/stat", encoding="ascii", errors="replace") as fh:
            return int(fh.read().rsplit(")", 1)[1].split()[19])
    except (OSError, ValueError, IndexError, TypeError):
        return None


def process_identity() -> dict:
    """What a sidecar records so that a reader can prove its writer dead: the boot id
    and the writer's start time (``pid`` and ``host`` are recorded beside them)."""
    return {"boot_id": _boot_id(), "pid_start": _pid_start(os.getpid())}


def writer_may_live(folder: Path, meta: dict) -> str | None:
    """Why the writer named by a sidecar that says ``running`` may still be alive (None
    when it is proven dead). Used before anything is moved aside, so that a deleted
    lock file cannot let a second writer take a live trial: on this host the PID must
    be gone (or be another process: other start time, other boot); from another host
    the samples must have stopped changing for :data:`FRESH_S`."""
    folder = Path(folder)
    pid, host = meta.get("pid"), meta.get("host")
    if host == socket.gethostname():
        if meta.get("boot_id") and _boot_id() and meta["boot_id"] != _boot_id():
            return None                          # written before a reboot
        if int(pid or -1) == os.getpid():
            return ("this process is writing it" if str(folder.resolve()) in _OPEN_HERE
                    else None)
        if not _pid_alive(pid):
            return None
        started = _pid_start(pid)
        if meta.get("pid_start") is not None and started is not None \
                and started != meta["pid_start"]:
            return None                          # the number was reused
        return f"its writer, PID {pid} on {host}, is alive"
    part = folder / PART
    try:
        age = time.time() - part.stat().st_mtime
    except OSError:
        return None
    if age < FRESH_S:
        return (f"its samples changed {age:.1f} s ago, written from {host or 'another host'} "
                f"(PID {pid}), whose processes cannot be seen from here")
    return None


def read_sidecar(folder: Path) -> dict:
    """The sidecar of a trial folder, checked for shape; TrialLogError naming the file if
    it is missing, not JSON, not an object, or has a ``spec`` that is not an object, a
    ``columns`` that is not a list of names, or a ``spec.dt`` that is not a positive
    finite number."""
    path = Path(folder) / SIDECAR
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise TrialLogError(f"{path}: no sidecar (is this a trial folder?)") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise TrialLogError(f"{path}: sidecar is not valid JSON ({exc})") from None
    except OSError as exc:
        raise TrialLogError(f"{path}: cannot read the sidecar ({exc})") from None
    if not isinstance(meta, dict):
        raise TrialLogError(f"{path}: sidecar must be a JSON object, got a "
                            f"{type(meta).__name__}")
    spec = meta.get("spec")
    if not isinstance(spec, dict):
        raise TrialLogError(f"{path}: 'spec' must be a JSON object, got {type(spec).__name__}")
    cols = meta.get("columns")
    if not (isinstance(cols, list) and cols and all(isinstance(c, str) for c in cols)
            and "t_s" in cols and "event" in cols):
        raise TrialLogError(f"{path}: 'columns' must be a list of column names with t_s and "
                            f"event, got {cols!r}")
    dt = spec.get("dt", meta.get("dt"))
    if isinstance(dt, bool) or not isinstance(dt, (int, float)) or not (math.isfinite(dt)
                                                                       and dt > 0):
        raise TrialLogError(f"{path}: spec.dt must be a positive finite number (s), got {dt!r}")
    return meta


def effective_status(folder: Path, meta: dict) -> str:
    """complete / aborted as recorded; ``running`` only while a live writer holds the
    trial's lock (experiments.locks), else ``incomplete``. Logs written before locks
    existed fall back to the writer's PID on this host."""
    status = meta.get("status", "incomplete")
    if status != "running":
        return status if status in ("complete", "aborted", "incomplete") else "incomplete"
    if lock_path(folder).exists():
        return "running" if is_locked(folder) else "incomplete"
    same_host = meta.get("host") == socket.gethostname()
    alive = same_host and _pid_alive(meta.get("pid")) and (Path(folder) / PART).exists()
    return "running" if alive else "incomplete"


def integrity_problems(frame: "pd.DataFrame", meta: dict, status: str) -> list[str]:
    """What is wrong with a log's rows against its sidecar: a complete or aborted log
    whose row count differs from ``n_samples``; ``t_s`` that does not start at 0 and
    advance by dt (a duplicated, missing or reordered row)."""
    out = []
    n = len(frame)
    if status in ("complete", "aborted") and meta.get("n_samples") != n:
        out.append(f"has {n} rows but the sidecar says n_samples = {meta.get('n_samples')!r}")
    if n:
        dt = float(meta["spec"].get("dt", meta.get("dt")))
        t = frame["t_s"].to_numpy(float)
        expected = np.arange(n) * dt
        off = np.abs(t - expected) > 1e-6 * max(1.0, dt)
        if off.any():
            k = int(np.flatnonzero(off)[0])
            what = ("repeats the row before it" if k and t[k] == t[k - 1] else
                    f"is t_s = {float(t[k])!r} where {expected[k]:.6g} s was due")
            out.append(f"line {k + 2} {what} (t_s must advance by dt = {dt:g} s)")
    return out


def _no_samples(folder: Path, meta: dict, status: str, warning: str) -> TrialLog:
    """The log of an unfinished trial whose writer died before any row: no rows."""
    import pandas as pd

    frame = pd.DataFrame({c: pd.Series(dtype=str if c == "event" else float)
                          for c in meta["columns"]})
    return TrialLog(folder, frame, meta, status, [warning], [])


_SCAN_CHUNK = 1 << 22
"""Bytes read at a time when checking the lines of a samples file (4 MiB)."""


def _ends(path: Path) -> tuple[str, bool, bool]:
    """The first line of a samples file, whether the file ends in a newline, and
    whether it holds any newline at all - from its first and last bytes only."""
    with open(path, "rb") as fh:
        head = fh.read(1 << 16)
        if not head:
            return "", True, False
        fh.seek(-1, os.SEEK_END)
        ends = fh.read(1) == b"\n"
    first = head.split(b"\n", 1)[0]
    has_newline = b"\n" in head or ends
    # a UTF-8 byte-order mark (a file saved again by a spreadsheet) is not part of the
    # header; pandas skips it too
    return (first.decode("utf-8", errors="replace").removeprefix("\ufeff").rstrip("\r"),
            ends, has_newline)


def _scan_lines(path: Path) -> np.ndarray:
    """The field count of every complete line of ``path`` (one ending in a newline),
    from its commas and newlines, read in chunks (the file is never held whole: numpy
    over 4 MiB at a time)."""
    counts: list[np.ndarray] = []
    carry = 0                  # commas of the line that runs on past the chunk
    with open(path, "rb") as fh:
        while chunk := fh.read(_SCAN_CHUNK):
            buf = np.frombuffer(chunk, np.uint8)
            newlines = np.flatnonzero(buf == 10)
            per_line = np.bincount(np.searchsorted(newlines, np.flatnonzero(buf == 44)),
                                   minlength=newlines.size + 1)
            per_line[0] += carry
            counts.append(per_line[:-1] + 1)
            carry = int(per_line[-1]) if newlines.size else int(per_line[0])
    return np.concatenate(counts) if counts else np.zeros(0, np.int64)


def _parse(path: Path, n_rows: int | None, columns: tuple):
    """The first ``n_rows`` data rows (None: all) by pandas (exact floats; only "nan"
    and "NaN" are missing values; blank lines kept as rows), or None when pandas finds a
    line with too many fields."""
    import pandas as pd

    try:
        return pd.read_csv(path, nrows=n_rows, **_exact_floats(), dtype={"event": str},
                           keep_default_na=False, encoding_errors="replace",
                           skip_blank_lines=False,
                           na_values={c: ["nan", "NaN"] for c in columns if c != "event"})
    except pd.errors.ParserError:
        return None
    except (OSError, ValueError) as exc:
        raise TrialLogError(f"{path}: cannot be parsed ({exc})") from None


def _has_short_rows(frame, columns: tuple) -> bool:
    """Whether a row may have lost fields: its last field is missing or empty (a short
    or blank line parses so), or that numeric column did not parse as numbers at all.
    A last column that is legitimately NaN only costs the full check."""
    if columns[-1] == "event":
        return True
    last = frame[columns[-1]]
    return last.dtype.kind != "f" or bool(last.isna().any())


def _check_fields(path: Path, columns: tuple, status: str, warnings: list) -> int:
    """Every line's field count (:func:`_scan_lines`): TrialLogError naming the first
    wrong line, except a last line of an unfinished log, which is dropped with a
    warning. Returns the number of complete lines to read."""
    fields = _scan_lines(path)
    n_lines = fields.size
    bad = np.flatnonzero(fields[1:] != len(columns)) + 2            # 1-based line numbers
    if bad.size:
        first = int(bad[0])
        if bad.size == 1 and first == n_lines and status != "complete":
            warnings.append(f"{path}: line {first} is incomplete; dropped")
            return n_lines - 1
        raise TrialLogError(f"{path}: line {first}: expected {len(columns)} fields, "
                            f"got {int(fields[first - 1])}")
    return n_lines


def _truncated(path: Path, line: int) -> str:
    return f"{path}: line {line} is truncated (no end of line); dropped"


def read_trial(folder: Path) -> TrialLog:
    """Read a trial folder into a DataFrame (exact floats) plus its sidecar.

    A truncated last line (a crash mid-write) is dropped and reported in
    ``warnings``; a malformed row elsewhere raises TrialLogError naming the file and
    line; rows that contradict the sidecar are listed in ``problems``
    (:func:`integrity_problems`). An unfinished trial whose writer died before its
    first row (logs written before the header came first) reads as no rows, with a
    warning.

    The lines are checked by counting their commas in chunks (numpy), and pandas parses
    the file itself, so a read takes about the time and memory of ``pandas.read_csv``
    on the same file (``python -m benchmarks read``).
    """
    folder = Path(folder)
    meta = read_sidecar(folder)
    status = effective_status(folder, meta)
    path = folder / SAMPLES
    if not path.exists():
        path = folder / PART
    columns = tuple(meta["columns"])
    if not path.exists():
        if status == "complete":
            raise TrialLogError(f"{folder}: no {SAMPLES} (status {status})")
        return _no_samples(folder, meta, status, f"{folder}: no samples file: the writer "
                           "stopped before its first row")
    try:
        header_line, ends_in_newline, has_newline = _ends(path)
    except OSError as exc:
        raise TrialLogError(f"{path}: cannot read ({exc})") from None
    warnings = []
    if not has_newline:              # not even the header line is complete
        if status == "complete":
            raise TrialLogError(f"{path}: empty file (no header)")
        return _no_samples(folder, meta, status, f"{path}: empty: the writer stopped before "
                           "its header")
    header = header_line.split(",")
    if tuple(header) != columns:
        raise TrialLogError(f"{path}: line 1: the header does not match the sidecar's columns "
                            f"(got {header[:4]}...)")
    # the samples' checksum (experiments.binding) is computed in a thread meanwhile
    sha256_of = checksum_later(path) if wants_checksum(meta, status, path) else None
    # Fast path: pandas parses the whole file. It refuses a line with too many fields;
    # a short line (or a blank one) leaves its last field empty, i.e. NaN - and only
    # then, or on a refusal, is every line's field count checked (_check_fields), which
    # names the first wrong line or drops an unfinished log's cut last line.
    frame = _parse(path, None, columns)
    if frame is not None and not ends_in_newline:
        warnings.append(_truncated(path, len(frame) + 1))
        frame = frame.iloc[:-1] if len(frame) else frame
    if frame is None or _has_short_rows(frame, columns):
        scan_warnings: list[str] = []
        n_lines = _check_fields(path, columns, status, scan_warnings)
        if not ends_in_newline:
            scan_warnings.insert(0, _truncated(path, n_lines + 1))
        warnings = scan_warnings
        frame = _parse(path, n_lines - 1, columns)
        if frame is None:
            raise TrialLogError(f"{path}: cannot be parsed as CSV")
    import pandas as pd

    numeric = [c for c in columns if c != "event"]
    for c in numeric:
        if frame[c].dtype.kind != "f":
            coerced = pd.to_numeric(frame[c], errors="coerce")
            missing = frame[c].isna() | frame[c].isin(["nan", "NaN"])    # NaN as written
            bad = (coerced.isna() & ~missing).to_numpy()
            if bad.any():
                row = int(bad.nonzero()[0][0])
                raise TrialLogError(f"{path}: line {row + 2}: column {c!r} has non-numeric "
                                    f"value {frame[c].iloc[row]!r}")
            frame[c] = coerced.astype(float)
    problems = [f"{path}: {p}" for p in integrity_problems(frame, meta, status)]
    bound = [f"{folder}: {p}"
             for p in binding_problems(folder, path, meta, status, frame, sha256_of)]
    return TrialLog(folder, frame, meta, status, warnings, problems + bound, bound)
