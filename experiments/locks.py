"""Advisory locks on trial folders, so that two processes never write one trial.

The writer of a trial holds an exclusive ``fcntl.flock`` on
``STUDY/PARTICIPANT/.NN-block-trial.lock`` (beside the trial folder, so it survives the
folder being moved aside) from before it decides what to do with the folder until the
log is finalised and indexed. The operating system releases the lock when the
writer's process ends in any way (``kill -9`` included), so a lock held by a dead
process is never in the way. The lock file holds ``PID HOST`` of the holder, for the
message a second process prints.

The lock file is not the only guard: deleting it while a trial runs lets a second
process take a new lock, so before anything is moved aside the life cycle also proves
the recorded writer dead (experiments.trial_log.writer_may_live: PID, start time and
boot id on this host; samples unchanged for 10 s from another host), and a writer whose
folder was moved under it refuses to mark it complete. Do not delete lock files of a
study that may be running; they are harmless leftovers only when nothing runs.

A reader that wants to know whether a trial marked ``running`` is being written tries
a shared lock for an instant (:func:`is_locked`). Locks work between processes on one
machine and, where the file system supports flock (local disks; NFS with lock
support), between machines.
"""

from __future__ import annotations

import fcntl
import os
import socket
import time
from pathlib import Path

__all__ = ["TrialLock", "LockBusy", "lock_path", "is_locked", "holder"]


class LockBusy(RuntimeError):
    """Another live process holds the trial's lock (the message names it)."""


def lock_path(folder: Path) -> Path:
    """The lock file of a trial folder (a dot file beside it)."""
    folder = Path(folder)
    return folder.parent / f".{folder.name}.lock"


def holder(folder: Path) -> str:
    """``PID N on HOST`` of the lock's last holder, as far as the lock file says."""
    try:
        pid, _, host = lock_path(folder).read_text(encoding="utf-8").strip().partition(" ")
        return f"PID {pid} on {host}" if pid else "another process"
    except OSError:
        return "another process"


def is_locked(folder: Path) -> bool:
    """Whether a live process holds the trial's exclusive lock now."""
    path = lock_path(folder)
    if not path.exists():
        return False
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except OSError:
        return True
    else:
        fcntl.flock(fd, fcntl.LOCK_UN)
        return False
    finally:
        os.close(fd)


def _same_file(fd: int, path: Path) -> bool:
    try:
        a, b = os.fstat(fd), os.stat(path)
    except OSError:
        return False
    return (a.st_dev, a.st_ino) == (b.st_dev, b.st_ino)


class TrialLock:
    """The exclusive lock of one trial folder; ``acquire()`` then ``release()`` (or a
    ``with`` block). ``wait_s`` > 0 waits that long for a busy lock; readers that test
    :func:`is_locked` hold it only for an instant, so a short retry rides over them."""

    def __init__(self, folder: Path, wait_s: float = 0.0):
        self.folder, self.wait_s = Path(folder), wait_s
        self.path = lock_path(folder)
        self.fd: int | None = None

    def acquire(self) -> "TrialLock":
        self.path.parent.mkdir(parents=True, exist_ok=True)
        deadline = time.monotonic() + max(self.wait_s, 0.2)
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                os.close(fd)
                if time.monotonic() >= deadline:
                    raise LockBusy(f"{self.folder} is being written by {holder(self.folder)}"
                                   ) from None
                time.sleep(0.02)
                continue
            if _same_file(fd, self.path):
                break
            # the file was deleted or replaced between open and flock: the lock we hold
            # is on a file nobody else will open; take the one at the path instead
            fcntl.flock(fd, fcntl.LOCK_UN)
            os.close(fd)
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()} {socket.gethostname()}\n".encode())
        self.fd = fd
        return self

    def release(self) -> None:
        if self.fd is not None:
            fcntl.flock(self.fd, fcntl.LOCK_UN)
            os.close(self.fd)
            self.fd = None

    def __enter__(self) -> "TrialLock":
        return self.acquire() if self.fd is None else self

    def __exit__(self, *exc) -> None:
        self.release()
