"""One background thread for the station's disk I/O (claiming and opening a trial,
finishing and indexing it, storing questionnaire answers and the participant form),
so the frame loop never waits on a disk. Jobs run in order; :meth:`IOThread.drain`
waits for all of them (at the end of a session)."""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor

__all__ = ["IOThread"]


class IOThread:
    def __init__(self):
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="station-io")
        self._jobs: list[Future] = []

    def submit(self, fn, *args, **kwargs) -> Future:
        fut = self._pool.submit(fn, *args, **kwargs)
        self._jobs.append(fut)
        return fut

    def drain(self) -> list[BaseException]:
        """Wait for every job; returns the exceptions jobs raised (they are also kept
        on their futures)."""
        errors = []
        for f in self._jobs:
            exc = f.exception()
            if exc is not None:
                errors.append(exc)
        self._jobs = [f for f in self._jobs if not f.done()]
        return errors

    def close(self) -> None:
        self._pool.shutdown(wait=True)
