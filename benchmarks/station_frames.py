"""Frame times of the station's trial screen, shared by the dummy-driver benchmark
(bench_station) and the real-window one (bench_xvfb, run in a child with DISPLAY set).

``measure(size, blank, paced, trial_s, kind)`` runs a real Station session: the
instructions and ready screens are passed with SPACE after the input guard, a scripted
helmsman alternates LEFT and RIGHT, and the trial's frames are timed. ``blank`` draws
nothing on the trial screen (the cost of clearing and presenting a frame);
``paced`` runs at 60 fps against the wall clock (late frames and stalls), otherwise as
fast as frames can be drawn with a simulated 60 fps clock (draw + present time).
"""
from __future__ import annotations

import gc
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pygame

from benchmarks.common import DP_PROTOCOL, ONE_TRIAL_PROTOCOL
from shiphandling.experiments.protocol import load_protocol
from shiphandling.ui.clock import FrameClock
from shiphandling.ui.station import State, Station


def _script(keys):
    def script(frame, st):
        if st.state in (State.INSTRUCTIONS, State.READY) and st.accepts_keys:
            pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=pygame.K_SPACE, mod=0, unicode=" "))
        if st.state == State.RUNNING:
            if frame % 120 == 0:
                k = keys[(frame // 120) % 2]
                pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=k, mod=0, unicode=""))
            if frame % 120 == 30:
                for k in keys:
                    pygame.event.post(pygame.event.Event(pygame.KEYUP, key=k, mod=0, unicode=""))
    return script


class FastUntilRunning:
    """A clock that advances one frame per call (FrameClock) until ``go_real()``, then
    follows the wall clock from there: a paced measurement spends no real time on the
    instructions, ready screen and countdown."""

    def __init__(self, fps: float = 60.0):
        self.frames, self._real_from = FrameClock(fps), None

    def go_real(self) -> None:
        self._real_from = (time.monotonic(), self.frames.t)

    def __call__(self) -> float:
        if self._real_from is None:
            return self.frames()
        wall0, t0 = self._real_from
        return t0 + time.monotonic() - wall0


def measure(size=(1920, 1080), blank=False, paced=False, trial_s=60.0, kind="course",
            frames=3000) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        text = (DP_PROTOCOL.format(allocator="explicit", duration=trial_s + 70, device="keyboard")
                if kind == "dp" else ONE_TRIAL_PROTOCOL.format(duration=trial_s + 70))
        (Path(tmp) / "p.toml").write_text(text)
        study = load_protocol(Path(tmp) / "p.toml")
        keys = (pygame.K_a, pygame.K_d) if kind == "dp" else (pygame.K_LEFT, pygame.K_RIGHT)
        clock = FastUntilRunning() if paced else FrameClock()
        st = Station(study, Path(tmp) / "s", participant="B1", size=size, clock=clock,
                     script=_script(keys), fps=None)
        if blank:
            st.draw_trial = lambda: None
        stamps, states = [], []
        inner = st.script

        def script(frame, s):
            inner(frame, s)
            if paced and s.state == State.RUNNING and s.fps is None:
                clock.go_real()               # from the trial's first frame: 60 fps, real
                s.fps = 60.0
            stamps.append(time.perf_counter())
            states.append(s.state)
            if s.state == State.RUNNING and (paced and s.fsclock.wall >= trial_s
                                            or not paced and sum(x == State.RUNNING for x in states) > frames):
                s.running = False
        st.script = script
        gc_pauses = []

        def on_gc(phase, info, t=[0.0]):
            if phase == "start":
                t[0] = time.perf_counter()
            else:
                gc_pauses.append((time.perf_counter() - t[0]) * 1e3)
        gc.callbacks.append(on_gc)
        try:
            st.run()
        finally:
            gc.callbacks.remove(on_gc)
        running = np.array([x == State.RUNNING for x in states])
        draw = np.array(st.frame_times)[running[: len(st.frame_times)]] * 1e3
        intervals = np.diff(np.array(stamps))[running[1:]] * 1e3
        clock = st.fsclock
        return {"frames": int(draw.size), "draw_median_ms": float(np.median(draw)),
                "draw_p99_ms": float(np.percentile(draw, 99)), "draw_max_ms": float(draw.max()),
                "interval_median_ms": float(np.median(intervals)),
                "interval_max_ms": float(intervals.max()),
                "late_frames": int((intervals > 1.5e3 / 60).sum()),
                "stalls_over_100ms": int((intervals > 100).sum()),
                "max_step_lag_ms": st.trial.max_lag * 1e3,
                "longest_frame_at": int(np.argmax(intervals)) if intervals.size else -1,
                "gc_max_ms": max(gc_pauses, default=0.0),
                "physics_steps": clock.steps if clock else 0}


MODES = {"blank": dict(blank=True), "course": dict(kind="course"), "dp": dict(kind="dp")}


def measure_all(size, frames: int, paced_s: float) -> dict:
    """Every measurement of one window size in one process: blank, course and DP, each
    as fast as frames draw (``frames`` frames) and paced at 60 fps (``paced_s`` s)."""
    out = {}
    for name, kw in MODES.items():
        out[name] = measure(size, frames=frames, trial_s=paced_s, **kw)
        out[f"{name}-paced"] = measure(size, paced=True, trial_s=paced_s, **kw)
    return out


if __name__ == "__main__":      # the child of bench_xvfb: python -m benchmarks.station_frames W H FRAMES PACED_S
    w, h, n, paced_s = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
    print(json.dumps(measure_all((w, h), n, paced_s)))
