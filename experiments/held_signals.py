"""Ctrl-C and SIGTERM held for a short step that should not be cut in the middle.

A group of virtual trials (experiments.grouped) is stepped together and only then
are its logs written, one after another. Interrupted while the logs were being
written, the trials not yet written were left ``running`` and so listed as
incomplete, though their samples were all computed. :func:`held_signals` holds
SIGINT and SIGTERM while the logs are written (a few seconds at most for the
largest group, experiments.group_size) and delivers them afterwards, so what
was computed is kept complete and the interrupt then ends the run as usual; a
second Ctrl-C is not held (the trials still unwritten stay incomplete, and the
next run redoes them).

Signals can be handled only in the main thread: elsewhere (a Dask worker thread)
nothing is held.
"""

from __future__ import annotations

import os
import signal
import threading
from contextlib import contextmanager

__all__ = ["held_signals", "Terminated", "terminate_as_interrupt"]

_ENDING = (signal.SIGTERM, signal.SIGHUP)
"""Signals that end a command like Ctrl-C does (SIGHUP: what a dropped ssh session sends)."""
_HELD = (signal.SIGINT, *_ENDING)


class Terminated(KeyboardInterrupt):
    """SIGTERM or SIGHUP, raised where the process is, so that it ends exactly as Ctrl-C
    does (a trial in progress is finalised ``aborted``, workers are stopped); the command
    line then exits with 128 + the signal number (143, 129)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name


def _raise_terminated(signum, frame):
    raise Terminated(signum)


@contextmanager
def terminate_as_interrupt():
    """In the block, SIGTERM and SIGHUP raise :class:`Terminated` (main thread only;
    the handlers before are restored after)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = {s: signal.getsignal(s) for s in _ENDING}
    for s in _ENDING:
        signal.signal(s, _raise_terminated)
    try:
        yield
    finally:
        _restore(before)


@contextmanager
def held_signals():
    """Hold SIGINT, SIGTERM and SIGHUP in the block (saying so on stderr at the first Ctrl-C);
    deliver the first one caught at its end."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught: list[int] = []
    before = {s: signal.getsignal(s) for s in _HELD}

    def hold(signum, frame):
        if caught and signum == signal.SIGINT:     # asked twice: stop now
            caught.clear()
            _restore(before)
            signal.raise_signal(signum)
            return
        if not caught and signum == signal.SIGINT:
            os.write(2, b"interrupted: writing the logs already computed, then stopping "
                        b"(Ctrl-C again stops now)\n")
        caught.append(signum)

    for s in _HELD:
        signal.signal(s, hold)
    try:
        yield
    finally:
        _restore(before)
        if caught:
            signal.raise_signal(caught[0])       # its own handler now: as if just sent


def _restore(handlers: dict) -> None:
    for s, h in handlers.items():
        signal.signal(s, h if h is not None else signal.SIG_DFL)
