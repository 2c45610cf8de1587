"""The DP station and headless DP trials.

1. Real-time loop of the DP station at 1920x1080 (SDL dummy driver), 3,000 trial
   frames at a simulated 60 fps with a moving stick: per-frame time of the physics
   steps due (allocation included) plus drawing and flip; median and 99th
   percentile with the explicit allocator (60 deg sectors), against the same loop
   with the online QP allocator (quadprog). Target: p99 under 8 ms.
2. Headless DP trial throughput: 300-s trials (20 Hz) with the automatic DP
   controller, logged as in `simulate`, per allocator; baseline: the online QP
   allocator in the same run, and real time.
"""
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import numpy as np  # noqa: E402
import pygame  # noqa: E402

from benchmarks.common import DP_PROTOCOL  # noqa: E402
from shiphandling.experiments.trial_run import run_trial  # noqa: E402
from shiphandling.experiments.protocol import load_protocol  # noqa: E402
from shiphandling.ui.clock import FrameClock  # noqa: E402
from shiphandling.ui.station import State, Station  # noqa: E402

FRAMES = 3000


class SweepStick:
    """Three axes sweeping slowly, so that the allocation changes every step."""

    def __init__(self):
        self.k = 0

    def get_axis(self, i):
        self.k += 1
        return 0.6 * np.sin(self.k / 3000.0 + 2.1 * i)

    def get_numaxes(self):
        return 3

    def get_name(self):
        return "sweep stick"

    def get_instance_id(self):
        return 0


def study(tmp, allocator, duration):
    path = Path(tmp) / f"{allocator}.toml"
    path.write_text(DP_PROTOCOL.format(allocator=allocator, duration=duration, device="joystick"))
    return load_protocol(path)


def station_frames(allocator: str) -> np.ndarray:
    """Per-frame ms of update (physics steps) + draw + flip over the trial frames."""
    with tempfile.TemporaryDirectory() as tmp:
        def script(frame, st):
            if st.state in (State.INSTRUCTIONS, State.READY) and st.accepts_keys:
                pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=pygame.K_SPACE,
                                                     mod=0, unicode=" "))

        st = Station(study(tmp, allocator, 600.0), Path(tmp) / "s", participant="B1",
                     size=(1920, 1080), clock=FrameClock(), script=script, fps=None)
        st.open_joystick = lambda index: SweepStick()
        update_ms = []
        update = st.update

        def timed_update(elapsed):
            t0 = time.perf_counter()
            update(elapsed)
            update_ms.append((time.perf_counter() - t0) * 1e3)

        st.update = timed_update
        running = []
        inner = st.script

        def watch(frame, s):
            inner(frame, s)
            running.append(s.state == State.RUNNING)
        st.script = watch
        st.run(max_frames=400 + FRAMES)
        pygame.display.quit()
        draw = np.array(st.frame_times) * 1e3
        keep = np.array(running[:draw.size])
        return (np.array(update_ms)[:draw.size] + draw)[keep][-FRAMES:]


def headless(allocator: str, n: int = 3, duration: float = 300.0) -> float:
    """Seconds per logged 300-s DP trial."""
    with tempfile.TemporaryDirectory() as tmp:
        spec = study(tmp, allocator, duration).trials_for("B1")[0]
        run_trial(spec, Path(tmp) / "warm")          # builds the explicit regions once
        t0 = time.perf_counter()
        for k in range(n):
            run_trial(spec, Path(tmp) / f"s{k}")
        return (time.perf_counter() - t0) / n


def allocation_us(allocator: str, taus: np.ndarray) -> float:
    """Microseconds per allocate() of the trial's allocator on recorded commands."""
    from shiphandling.specs.dp import allocator_for

    with tempfile.TemporaryDirectory() as tmp:
        spec = study(tmp, allocator, 60.0).trials_for("B1")[0]
    alloc = allocator_for(spec.allocator, spec.layout)
    t0 = time.perf_counter()
    for tau in taus:
        alloc.allocate(tau)
    return (time.perf_counter() - t0) / len(taus) * 1e6


def main():
    rng = np.random.default_rng(0)
    taus = rng.uniform(-1, 1, (20000, 3)) * np.array([3.0, 3.0, 60.0])   # allocator units
    us = {a: allocation_us(a, taus) for a in ("qp", "explicit", "conventional")}
    print("allocate() per step: " + ", ".join(f"{a} {v:.1f} us" for a, v in us.items())
          + f" (qp / explicit = {us['qp'] / us['explicit']:.2f}x); one physics step at 20 Hz "
          "every 3 frames at 60 fps")
    results = {a: station_frames(a) for a in ("qp", "explicit")}
    for a, t in results.items():
        print(f"DP station 1920x1080, {a:8s}: {t.size} frames, median {np.median(t):.2f} ms, "
              f"p99 {np.percentile(t, 99):.2f} ms (target p99 < 8 ms)")
    q, e = results["qp"], results["explicit"]
    print(f"explicit vs qp: median {np.median(q) / np.median(e):.2f}x, "
          f"p99 {np.percentile(q, 99) / np.percentile(e, 99):.2f}x (qp time / explicit time)")
    base = headless("qp")
    print(f"headless DP trial (300 s at 20 Hz, logged): qp {base:.2f} s/trial "
          f"({300 / base:.0f}x real time)")
    for a in ("explicit", "conventional"):
        s = headless(a)
        print(f"  {a:12s} {s:.2f} s/trial ({300 / s:.0f}x real time, {base / s:.2f}x the qp rate)")


if __name__ == "__main__":
    main()
