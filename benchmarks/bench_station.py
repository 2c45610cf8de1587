"""Frame time of the helm station's trial screen at 1920x1080 with every instrument
(SDL dummy driver): median and 99th percentile of draw + flip over 3,000 frames at a
simulated 60 fps, the physics-step lag behind wall time, and missed steps.
Target: 99th percentile under 8 ms; zero missed physics steps.
Baseline: the same loop drawing only a cleared screen (the fixed cost of a frame).
The real-window figures (Xvfb) are bench_xvfb.
"""
import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

from benchmarks.station_frames import measure  # noqa: E402


def main():
    base = measure(blank=True)
    res = measure()
    print(f"trial screen 1920x1080, {res['frames']} frames: median {res['draw_median_ms']:.2f} ms, "
          f"p99 {res['draw_p99_ms']:.2f} ms (target < 8 ms); blank-screen baseline "
          f"median {base['draw_median_ms']:.2f} ms, p99 {base['draw_p99_ms']:.2f} ms")
    print(f"physics: {res['physics_steps']} steps, max step lag {res['max_step_lag_ms']:.1f} ms "
          "(one frame is 16.7 ms)")


if __name__ == "__main__":
    main()
