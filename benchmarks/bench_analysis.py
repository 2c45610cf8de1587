"""Analysis speed: full analysis of a 20-minute, 20 Hz log (spectra, describing function,
loop measures with intervals, scores, McRuer fit, linearity test; no plotting), and reports with figures for a study of
50 trials. Targets: analysis under 0.2 s; the 50-trial study with reports under 1 minute.
Baseline for the first figure: reading the same log from disk (what any analysis pays).
"""
import tempfile
import time
from pathlib import Path

from analysis.helmsman.trial import analyze_trial
from benchmarks.common import ONE_TRIAL_PROTOCOL as PROTOCOL
from experiments import kinds
from experiments.analyze import analyze_paths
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
        run_batch(batch_specs(load_protocol(tmp / "study.toml"), participant_ids(50)),
                  tmp / "study", workers=2, progress=False)
        t0 = time.perf_counter()
        res = analyze_paths([tmp / "study"], report_dir=tmp / "report")
        t_rep = time.perf_counter() - t0
        print(f"study of {len(res.analyses)} ten-minute trials: analysis + catalogue + HTML "
              f"reports with {4 * len(res.analyses) + 2} figures in {t_rep:.1f} s "
              f"(target < 60 s)")


if __name__ == "__main__":
    main()
