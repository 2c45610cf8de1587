"""Render every station screen to PNG (``main.py trial --screenshots DIR``), for the
first trial of the protocol (course keeping or DP).

Runs the real Station under whatever video driver is active (dummy when there is
no display) with a simulated clock, scripted keys and a helm input, at 1024x768
and 1920x1080, and saves one PNG per screen and size.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import pygame

from .screens import screen_for
from .station import State, Station

__all__ = ["render_screens", "SIZES"]

SIZES = ((1024, 768), (1920, 1080))


class FakeClock:
    """Monotonic time advanced by hand."""

    def __init__(self):
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def key(k, unicode=""):
    return pygame.event.Event(pygame.KEYDOWN, key=k, unicode=unicode, mod=0)


def render_screens(study, out_dir: Path, sizes=SIZES) -> list[Path]:
    out_dir = Path(out_dir)
    saved = []
    for w, h in sizes:
        clock = FakeClock()
        with tempfile.TemporaryDirectory() as logs:
            st = Station(study, logs, participant=None, size=(w, h), clock=clock, fps=None)

            def shot(name):
                saved.append(st.screenshot(out_dir / f"{w}x{h}" / f"{name}.png"))

            def run(seconds, frames_per_s=30):
                for _ in range(int(seconds * frames_per_s)):
                    clock.t += 1.0 / frames_per_s
                    for ev in pygame.event.get():
                        st.handle(ev)
                    st.update(1.0 / frames_per_s)

            for ch in "P007":
                st.handle(key(ord(ch.lower()), ch))
            shot("01-participant")
            st.handle(key(pygame.K_RETURN))
            shot("02-instructions")
            st.handle(key(pygame.K_SPACE))
            shot("03-ready")
            st.handle(key(pygame.K_SPACE))
            st.update(0.5)
            shot("04-countdown")
            st.update(3.0)
            for k, held, after in screen_for(st.spec).screenshot_keys:
                st.handle(key(k))
                run(held)
                st.handle(pygame.event.Event(pygame.KEYUP, key=k, mod=0))
                run(after)
            shot("05-trial")
            st.handle(key(pygame.K_p))
            shot("06-paused")
            st.handle(key(pygame.K_p))
            st.handle(key(pygame.K_ESCAPE))
            shot("07-confirm-abort")
            st.handle(key(pygame.K_n))
            st.state = State.DEVICE_LOST
            st.fsclock.pause()
            shot("08-device-lost")
            st.handle(key(pygame.K_k))
            st.handle(key(pygame.K_ESCAPE))
            st.handle(key(pygame.K_y))
            shot("09-rest")
            st.last_feedback = 1.23
            st.state = State.FEEDBACK
            shot("10-feedback")
            st.state = State.END
            shot("11-end")
        pygame.display.quit()
    return saved
