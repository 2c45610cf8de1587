"""Worker processes that never outlive the process that started them.

Each local worker of ``batch`` (and of report drawing) runs :func:`init_worker` first:

- it asks Linux to send it SIGKILL when its parent dies (``prctl(PR_SET_PDEATHSIG)``),
  and a watchdog thread ends it when its parent process changes (every platform), so
  a ``kill -9`` of ``batch`` leaves no orphan writing trials; a parent that died while
  the worker was still starting (before the request, so no signal comes) ends it at
  once;
- Ctrl-C (SIGINT, which the terminal sends to the whole process group) is ignored:
  the parent decides; SIGTERM ends the trial in progress as ``aborted`` (it raises
  SystemExit inside the trial loop, which the life cycle records). Only the first
  SIGTERM does: later ones are ignored, so that a second one (the pool's manager
  thread terminates every worker when one of them exits) cannot cut the finalising
  of that trial in the middle and leave it ``running``.

:func:`stop_workers` is what the parent does on Ctrl-C: cancel what has not started,
SIGTERM the workers, wait for them.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import threading
import time

__all__ = ["init_worker", "stop_workers", "worker_task", "PARENT_POLL_S"]

PARENT_POLL_S = 0.5
STOP_TIMEOUT_S = 30.0
"""How long :func:`stop_workers` waits for SIGTERMed workers to finalise their trials
(a few hundredths of a second on an idle machine; generous for a loaded one)."""
_PR_SET_PDEATHSIG = 1


def _parent_pid() -> int:
    """The process that started this worker (recorded at its start, so a parent that
    died while the worker was still importing is not mistaken for init or a
    subreaper)."""
    started_by = multiprocessing.parent_process()
    return started_by.pid if started_by is not None and started_by.pid else os.getppid()


def _die_with_parent() -> None:
    parent = _parent_pid()
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent:      # it died before the request: nobody will signal us
        os._exit(137)

    def watch():
        while True:
            time.sleep(PARENT_POLL_S)
            if os.getppid() != parent:
                os._exit(137)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


_stopping = False
"""Set by the first SIGTERM: the worker finishes what it was doing (its trial ends
``aborted``) and then takes no more work."""


def _terminate(signum, frame):
    global _stopping
    if _stopping:           # already ending the trial in progress: let it finish
        return
    _stopping = True
    raise SystemExit(128 + signum)


def worker_task(fn, *args):
    """Run ``fn(*args)`` in a worker, unless a SIGTERM has come: the pool catches the
    SystemExit of an aborted task and would hand the worker its next queued task (a
    trial opened after the stop, then killed and left incomplete). A stopping worker
    exits instead, before starting anything and after the task it was in."""
    if _stopping:
        os._exit(128 + signal.SIGTERM)
    try:
        return fn(*args)
    finally:
        if _stopping:
            os._exit(128 + signal.SIGTERM)


def init_worker() -> None:
    """Run first in every worker process (module docstring); for workers started by
    spawn or fork, whose OS parent is the process that started them."""
    _die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)    # the parent handles it and stops us
    signal.signal(signal.SIGTERM, _terminate)


def stop_workers(pool, timeout_s: float = STOP_TIMEOUT_S) -> None:
    """Cancel a ProcessPoolExecutor's pending work, SIGTERM its workers (their trials
    end as aborted) and wait for them, at most ``timeout_s`` (then SIGKILL: a trial
    still finalising is left incomplete, and the next run redoes it)."""
    procs = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    deadline = time.monotonic() + timeout_s
    for p in procs:
        p.join(max(0.0, deadline - time.monotonic()))
        if p.is_alive():
            p.kill()
    # let the pool's manager thread see its workers gone and end (it closes its wake-up
    # pipe as it ends): on Python 3.11 the exit hook of concurrent.futures otherwise races
    # it and can print "Bad file descriptor" after the command's last line (seen under load)
    manager = getattr(pool, "_executor_manager_thread", None)
    if manager is not None:
        manager.join(max(1.0, deadline - time.monotonic()))
