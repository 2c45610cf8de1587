"""The station in a real X window (Xvfb), at 1280x800 and 1920x1080: draw + present time
of the trial screen (course keeping and DP) over 3,000 frames against the same loop
presenting a blank screen of the same size (the X server's cost of a frame), and, paced
at 60 fps against the wall clock for 30 s of trial, late frames (> 1.5 frame times) and
stalls over 100 ms. Targets: the station adds at most 3 ms median over the blank
present; no stall over 100 ms.

Needs Xvfb (``apt-get install xvfb``); each measurement runs in a child process with its
own X server (``python -m benchmarks xvfb``).
"""
import json
import os
import shutil
import subprocess
import sys
import time

SIZES = ((1280, 800), (1920, 1080))


def _free_display() -> int:
    n = 90
    while os.path.exists(f"/tmp/.X11-unix/X{n}") or os.path.exists(f"/tmp/.X{n}-lock"):
        n += 1
    return n


def _child(display: int, w: int, h: int, mode: str, kind: str) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("SDL_VIDEODRIVER", "WAYLAND_DISPLAY")}
    env.update(DISPLAY=f":{display}", SDL_AUDIODRIVER="dummy", PYGAME_HIDE_SUPPORT_PROMPT="1")
    r = subprocess.run([sys.executable, "-m", "benchmarks.station_frames", str(w), str(h), mode,
                        kind], env=env, capture_output=True, text=True, timeout=900)
    if r.returncode:
        raise RuntimeError(r.stderr[-2000:])
    return json.loads(r.stdout.strip().splitlines()[-1])


def main():
    if shutil.which("Xvfb") is None:
        print("Xvfb is not installed (apt-get install -y xvfb): no real-window figures")
        return
    for w, h in SIZES:
        display = _free_display()
        server = subprocess.Popen(["Xvfb", f":{display}", "-screen", "0", f"{w}x{h}x24", "-nolisten",
                                   "tcp"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            time.sleep(1.0)
            blank = _child(display, w, h, "blank", "course")
            print(f"{w}x{h} Xvfb, blank present: median {blank['draw_median_ms']:.1f} ms, "
                  f"p99 {blank['draw_p99_ms']:.1f} ms")
            for kind in ("course", "dp"):
                res = _child(display, w, h, "station", kind)
                paced = _child(display, w, h, "station-paced", kind)
                print(f"{w}x{h} Xvfb, {kind} station: median {res['draw_median_ms']:.1f} ms "
                      f"(+{res['draw_median_ms'] - blank['draw_median_ms']:.1f} ms over blank; "
                      f"target +3), p99 {res['draw_p99_ms']:.1f} ms, max {res['draw_max_ms']:.0f} ms; "
                      f"paced 60 fps for 30 s: {paced['late_frames']} late of {paced['frames']} "
                      f"frames ({100 * paced['late_frames'] / max(paced['frames'], 1):.1f} %), "
                      f"longest frame {paced['interval_max_ms']:.0f} ms (trial frame "
                      f"{paced['longest_frame_at']}; longest GC pause {paced['gc_max_ms']:.0f} ms), "
                      f"{paced['stalls_over_100ms']} stalls > 100 ms")
        finally:
            server.terminate()
            server.wait(10)


if __name__ == "__main__":
    main()
