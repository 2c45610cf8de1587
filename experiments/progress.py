"""Progress bars with rate and ETA (tqdm) on stderr, for batch, analyze, reports and the
limits study. Quiet when stderr is not a terminal (logs, pipes, CI) or when asked
(``--quiet``); ``SHIPHANDLING_PROGRESS=1`` forces the bar on (for tests)."""

from __future__ import annotations

import os
import sys

__all__ = ["Progress", "progress_wanted"]


def progress_wanted(quiet: bool = False, stream=None) -> bool:
    """Whether to draw a bar: not quiet, and a terminal (or forced by the environment)."""
    if quiet:
        return False
    if os.environ.get("SHIPHANDLING_PROGRESS") == "1":
        return True
    stream = stream or sys.stderr
    return bool(getattr(stream, "isatty", lambda: False)())


def _no_monitor_thread() -> None:
    """tqdm's monitor thread (it only tunes how often a bar redraws) would make every
    command multi-threaded, and a multi-threaded process forks no workers safely
    (experiments.analyze.can_fork_safely)."""
    from tqdm import tqdm

    tqdm.monitor_interval = 0


class Progress:
    """``Progress(total, label)``; ``advance(ok, n)`` per finished item; ``close()``."""

    def __init__(self, total: int, label: str = "trials", stream=None, quiet: bool = False):
        from tqdm import tqdm

        _no_monitor_thread()
        self.total, self.done, self.failed = total, 0, 0
        self.label = label
        stream = stream or sys.stderr
        self._bar = tqdm(total=total, unit=f" {label}", file=stream, dynamic_ncols=True,
                         disable=not progress_wanted(quiet, stream), smoothing=0.1,
                         bar_format="{l_bar}{bar}| {n_fmt}/{total_fmt}{unit} "
                                    "[{elapsed}<{remaining}, {rate_fmt}]{postfix}")

    def advance(self, ok: bool = True, n: int = 1) -> None:
        """``n`` more items finished (all ok, or all failed)."""
        self.done += n
        self.failed += 0 if ok else n
        if self.failed:
            self._bar.set_postfix_str(f"{self.failed} failed", refresh=False)
        self._bar.update(n)

    def close(self) -> None:
        self._bar.close()
