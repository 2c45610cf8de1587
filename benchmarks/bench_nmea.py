"""NMEA output's cost to the trial loop: a 10-minute course-keeping trial (A10-10, heavy
sea, McRuer helmsman) headless through the life cycle, without NMEA (the baseline) and
with NMEA to one and to three loopback targets at the default rates, medians of 5 runs.
A station step has 50 ms of budget at 20 Hz; the added cost per step is printed."""
import statistics
import tempfile
import time
from pathlib import Path

from shiphandling.experiments.adhoc import single_trial_spec
from shiphandling.experiments.trial_run import run_trial
from shiphandling.experiments.nmea import settings_from


def _time(nmea, tmp: Path, label: str) -> float:
    times = []
    for k in range(5):
        spec = single_trial_spec("A10-10", "heavy", 600.0, seed=k, participant=f"b-{label}")
        t0 = time.perf_counter()
        run_trial(spec, tmp / f"{label}{k}", nmea=nmea)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        base = _time(None, tmp, "base")
        one = _time(settings_from(["udp://127.0.0.1:10110"]), tmp, "one")
        three = _time(settings_from([f"udp://127.0.0.1:{p}" for p in (10110, 10111, 10112)]),
                      tmp, "three")
        steps = 12000
        print(f"10-min trial, {steps} steps; baseline without NMEA: {base:.3f} s "
              f"({base / steps * 1e6:.1f} us/step)")
        for label, t in (("NMEA, 1 target", one), ("NMEA, 3 targets", three)):
            print(f"{label:16s} {t:.3f} s  ratio {t / base:.2f}x  +{(t - base) / steps * 1e6:.1f} "
                  "us/step (of a 50,000 us step budget)")


if __name__ == "__main__":
    main()
