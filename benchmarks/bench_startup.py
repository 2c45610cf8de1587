"""Start-up: wall time of short commands in a fresh interpreter (medians of 5), against
the interpreter starting and importing numpy (what every command pays).

Commands: ``main.py --help``, ``ships``, ``simulate`` of one 600-s trial (a tuned McRuer
helmsman and its CSV log) and ``analyze`` of that trial (spectra, describing function,
loop measures: scipy.signal and pandas are imported because they are used).
Target (issue 21): ``ships`` <= 0.5 s.
"""
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REPEAT = 5


def wall(args: list[str]) -> float:
    times = []
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        subprocess.run([sys.executable, *args], check=True, stdout=subprocess.DEVNULL,
                       cwd=ROOT)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main():
    base = wall(["-c", "import numpy"])
    print(f"baseline python -c 'import numpy': {base:.2f} s")
    main_py = str(ROOT / "main.py")
    with tempfile.TemporaryDirectory() as tmp:
        rows = [("--help", [main_py, "--help"]), ("ships", [main_py, "ships"])]
        for label, args in rows:
            t = wall(args)
            note = f"; {'meets' if t <= 0.5 else 'misses'} <= 0.5 s" if label == "ships" else ""
            print(f"main.py {label:28s} {t:.2f} s (+{t - base:.2f} s over the baseline{note})")
        times = []
        for k in range(REPEAT):                   # a new folder each time: the trial runs
            out = Path(tmp) / f"s{k}"
            t0 = time.perf_counter()
            subprocess.run([sys.executable, main_py, "simulate", "--ship", "A10-10", "--sea",
                            "heavy", "--duration", "600", "--out", str(out)], check=True,
                           stdout=subprocess.DEVNULL, cwd=ROOT)
            times.append(time.perf_counter() - t0)
        t = statistics.median(times)
        print(f"main.py simulate (one 600-s trial)   {t:.2f} s (+{t - base:.2f} s)")
        folder = next((Path(tmp) / "s0").rglob("trial.json")).parent
        t = wall([main_py, "analyze", str(folder)])
        print(f"main.py analyze (that trial)         {t:.2f} s (+{t - base:.2f} s)")


if __name__ == "__main__":
    main()
