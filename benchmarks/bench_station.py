"""Frame time of the helm station's trial screen at 1920x1080 with every instrument
(SDL dummy driver): median and 99th percentile of draw + flip over 3,000 frames at a
simulated 60 fps, the physics-step lag behind wall time, and missed steps.
Target: 99th percentile under 8 ms; zero missed physics steps.
Baseline: the same loop drawing only a cleared screen (the fixed cost of a frame).
"""
import os
import tempfile
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import numpy as np  # noqa: E402
import pygame  # noqa: E402

from benchmarks.common import ONE_TRIAL_PROTOCOL  # noqa: E402
from experiments.protocol import load_protocol  # noqa: E402
from ui.clock import FrameClock  # noqa: E402
from ui.station import Station  # noqa: E402

FRAMES = 3000


def run(blank: bool):
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "p.toml").write_text(ONE_TRIAL_PROTOCOL.format(duration=600.0))
        study = load_protocol(Path(tmp) / "p.toml")

        def script(frame, st):
            if frame in (1, 2):
                pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=pygame.K_SPACE, mod=0, unicode=" "))
            if frame % 120 == 0:
                k = pygame.K_LEFT if (frame // 120) % 2 else pygame.K_RIGHT
                pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=k, mod=0, unicode=""))
            if frame % 120 == 30:
                for k in (pygame.K_LEFT, pygame.K_RIGHT):
                    pygame.event.post(pygame.event.Event(pygame.KEYUP, key=k, mod=0, unicode=""))

        st = Station(study, Path(tmp) / "s", participant="B1", size=(1920, 1080), clock=FrameClock(),
                     script=script, fps=None)
        if blank:
            st.draw_trial = lambda: None
        st.run(max_frames=200 + FRAMES)
        times = np.array(st.frame_times[200:]) * 1e3      # trial frames only
        clock = st.fsclock
        expected = int(clock.wall / clock.dt + 1e-9)
        return times, clock, expected, st


def main():
    base, _, _, _ = run(blank=True)
    times, clock, expected, st = run(blank=False)
    print(f"trial screen 1920x1080, {times.size} frames: median {np.median(times):.2f} ms, "
          f"p99 {np.percentile(times, 99):.2f} ms (target < 8 ms); blank-screen baseline "
          f"median {np.median(base):.2f} ms, p99 {np.percentile(base, 99):.2f} ms")
    print(f"physics: {clock.steps} steps for {clock.wall:.1f} s of wall time "
          f"(missed {expected - clock.steps}), max drift {clock.max_drift * 1e3:.1f} ms, "
          f"max step lag {st._max_lag * 1e3:.1f} ms (one frame is 16.7 ms)")


if __name__ == "__main__":
    main()
