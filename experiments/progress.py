"""A dependency-free text progress bar for batch runs (to stderr)."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """``Progress(total)``; call ``advance()`` per finished item; ``close()`` ends the line."""

    def __init__(self, total: int, label: str = "trials", stream=None, width: int = 30):
        self.total, self.done, self.failed = total, 0, 0
        self.label, self.width = label, width
        self.stream = stream or sys.stderr
        self.t0 = time.monotonic()
        self._draw()

    def advance(self, ok: bool = True, n: int = 1) -> None:
        """``n`` more items finished (all ok, or all failed)."""
        self.done += n
        self.failed += 0 if ok else n
        self._draw()

    def _draw(self) -> None:
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(frac * self.width)
        rate = self.done / max(time.monotonic() - self.t0, 1e-9)
        fail = f", {self.failed} failed" if self.failed else ""
        self.stream.write(f"\r[{bar:<{self.width}}] {self.done}/{self.total} {self.label} "
                          f"({rate:.1f}/s{fail})")
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()
