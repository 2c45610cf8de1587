"""The station in a real X window (Xvfb), at 1280x800 and 1920x1080: draw + present time
of the trial screen (course keeping and DP) over 600 frames against the same loop
presenting a blank screen of the same size, measured in the same process (the X server's
cost of a frame), and, paced at 60 fps against the wall clock for 8 s of trial, late
frames (> 1.5 frame times) and stalls over 100 ms. Targets: the station adds at most 3 ms
median over the blank present; no stall over 100 ms. The whole benchmark takes about 2-3
minutes on an idle 2-core machine (it took 869 s on a busy one before the instructions,
ready screen and countdown were run on a simulated clock and one process did a size).

Two controls say whose a late frame is: the same paced run presenting a blank screen,
and, with no pygame, X server or I/O at all, a pure-Python loop doing 2 ms of arithmetic
per 60 fps frame (``machine_control``). Late frames and stalls the control shows too are
the machine's (a virtual machine's scheduler), not the station's.

Needs Xvfb (``apt-get install xvfb``); each size runs in a child process with its own X
server (``python -m benchmarks xvfb``).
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


def machine_control(seconds: float = 30.0, work_ms: float = 2.0, fps: float = 60.0) -> dict:
    """Late frames of a loop paced like the station but doing only pure-Python arithmetic."""
    period = 1.0 / fps

    def work(n):
        x = 0.0
        for i in range(n):
            x += i * 0.5
        return x

    n, t0 = 1000, time.perf_counter()
    work(n)
    n = max(1000, int(n * work_ms * 1e-3 / max(time.perf_counter() - t0, 1e-6)))
    stamps, deadline = [], time.perf_counter()
    end = deadline + seconds
    while deadline < end:
        work(n)
        stamps.append(time.perf_counter())
        deadline += period
        pause = deadline - time.perf_counter()
        if pause > 0:
            time.sleep(pause)
        else:
            deadline = time.perf_counter()
    gaps = [(b - a) * 1e3 for a, b in zip(stamps, stamps[1:])]
    return {"frames": len(gaps), "late_frames": sum(g > 1.5e3 * period for g in gaps),
            "stalls_over_100ms": sum(g > 100 for g in gaps), "interval_max_ms": max(gaps)}


def _paced_summary(p: dict) -> str:
    return (f"{p['late_frames']} late of {p['frames']} frames "
            f"({100 * p['late_frames'] / max(p['frames'], 1):.1f} %), longest frame "
            f"{p['interval_max_ms']:.0f} ms, {p['stalls_over_100ms']} stalls > 100 ms")


FRAMES, PACED_S, CONTROL_S = 600, 8.0, 8.0


def _child(display: int, w: int, h: int) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("SDL_VIDEODRIVER", "WAYLAND_DISPLAY")}
    env.update(DISPLAY=f":{display}", SDL_AUDIODRIVER="dummy", PYGAME_HIDE_SUPPORT_PROMPT="1")
    r = subprocess.run([sys.executable, "-m", "benchmarks.station_frames", str(w), str(h),
                        str(FRAMES), str(PACED_S)], env=env, capture_output=True, text=True,
                       timeout=900)
    if r.returncode:
        raise RuntimeError(r.stderr[-2000:])
    return json.loads(r.stdout.strip().splitlines()[-1])


def _wait_for_server(display: int, server, timeout_s: float = 30.0) -> None:
    """Until the X server's socket exists (polled: a busy machine starts it slowly)."""
    deadline = time.monotonic() + timeout_s
    while not os.path.exists(f"/tmp/.X11-unix/X{display}"):
        if server.poll() is not None or time.monotonic() > deadline:
            raise RuntimeError(f"Xvfb :{display} did not start")
        time.sleep(0.05)


def report(w: int, h: int, res: dict) -> list[str]:
    """The lines printed for one window size (``res``: station_frames.measure_all)."""
    blank = res["blank"]
    lines = [f"{w}x{h} Xvfb, blank present: median {blank['draw_median_ms']:.1f} ms, "
             f"p99 {blank['draw_p99_ms']:.1f} ms; paced 60 fps for {PACED_S:.0f} s: "
             f"{_paced_summary(res['blank-paced'])}"]
    for kind in ("course", "dp"):
        one, paced = res[kind], res[f"{kind}-paced"]
        lines.append(
            f"{w}x{h} Xvfb, {kind} station: median {one['draw_median_ms']:.1f} ms "
            f"(+{one['draw_median_ms'] - blank['draw_median_ms']:.1f} ms over blank; target "
            f"+3), p99 {one['draw_p99_ms']:.1f} ms (+{one['draw_p99_ms'] - blank['draw_p99_ms']:.1f}"
            f" over blank), max {one['draw_max_ms']:.0f} ms; paced 60 fps for {PACED_S:.0f} s: "
            f"{_paced_summary(paced)} (longest at trial frame {paced['longest_frame_at']}; "
            f"longest GC pause {paced['gc_max_ms']:.0f} ms)")
    return lines


def main():
    if shutil.which("Xvfb") is None:
        print("Xvfb is not installed (apt-get install -y xvfb): no real-window figures")
        return
    control = machine_control(CONTROL_S)
    print(f"machine control (pure Python, 2 ms of work per frame, paced 60 fps for "
          f"{CONTROL_S:.0f} s, no pygame or X): {_paced_summary(control)}")
    for w, h in SIZES:
        display = _free_display()
        server = subprocess.Popen(["Xvfb", f":{display}", "-screen", "0", f"{w}x{h}x24", "-nolisten",
                                   "tcp"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            _wait_for_server(display, server)
            for line in report(w, h, _child(display, w, h)):
                print(line)
        finally:
            server.terminate()
            server.wait(10)


if __name__ == "__main__":
    main()
