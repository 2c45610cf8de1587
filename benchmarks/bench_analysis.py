"""Analysis speed: full analysis of a 20-minute, 20 Hz log (spectra, describing function,
loop measures with intervals, scores, McRuer fit, linearity test; no plotting), and
``analyze STUDY --report DIR`` from the command line (a fresh process: imports included)
for studies of 20 and 50 ten-minute trials, each against ``analyze STUDY`` without
reports in the same run. Targets: analysis under 0.2 s; the 20-trial study with reports
<= 5 s (issue 21).
Baseline for the first figure: reading the same log from disk (what any analysis pays).
"""
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def cli_seconds(*args) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, str(ROOT / "main.py"), *map(str, args)], check=True,
                   stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0

from analysis.helmsman.trial import analyze_trial
from benchmarks.common import ONE_TRIAL_PROTOCOL as PROTOCOL
from experiments import kinds
from experiments.batch import batch_specs, participant_ids, run_batch
from experiments.protocol import load_protocol
from experiments.trial_log import read_trial


def main():
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "long.toml").write_text(PROTOCOL.format(duration=1200.0))
        run_batch(batch_specs(load_protocol(tmp / "long.toml"), ["P001"]), tmp / "long",
                  progress=False)
        folder = next((tmp / "long").rglob("trial.json")).parent
        t0 = time.perf_counter()
        log = read_trial(folder)
        t_read = time.perf_counter() - t0
        spec = kinds.spec_from_meta(log.meta)
        analyze_trial(log.frame, spec, log.meta)       # warm-up (imports, caches)
        n = 10
        t0 = time.perf_counter()
        for _ in range(n):
            a = analyze_trial(log.frame, spec, log.meta)
        t_an = (time.perf_counter() - t0) / n
        print(f"20-min 20 Hz log ({len(log.frame)} samples): read {t_read:.3f} s (baseline), "
              f"full analysis {t_an:.3f} s per trial (target < 0.2 s), "
              f"crossover {a.loop.crossover_rad_s:.3f} rad/s")
        (tmp / "study.toml").write_text(PROTOCOL.format(duration=600.0))
        for n in (20, 50):
            study = tmp / f"study{n}"
            run_batch(batch_specs(load_protocol(tmp / "study.toml"), participant_ids(n)),
                      study, workers=2, progress=False)
            base = cli_seconds("analyze", study, "--json")
            t_rep = cli_seconds("analyze", study, "--report", tmp / f"report{n}")
            pngs = len(list((tmp / f"report{n}").rglob("*.png")))
            target = f" ({'meets' if t_rep <= 5 else 'misses'} <= 5 s)" if n == 20 else ""
            print(f"study of {n} ten-minute trials: analyze without reports {base:.1f} s "
                  f"(baseline); with reports ({pngs} figures) {t_rep:.1f} s, "
                  f"{t_rep / base:.1f}x{target}")


if __name__ == "__main__":
    main()
