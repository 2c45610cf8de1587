"""Analysis speed: full analysis of a 20-minute, 20 Hz log (spectra, describing function,
loop measures with intervals, scores, McRuer fit, linearity and stationarity tests; no
plotting), and ``analyze STUDY --report DIR`` from the command line (a fresh process:
imports included) for studies of 20 and 50 ten-minute trials, each against
``analyze STUDY`` without reports in the same run. Targets: analysis about 0.1 s
(issue 32); the 20-trial study with reports <= 5 s (issue 21; dropped, still printed
for the record).
Baseline for the first figure: reading the same log from disk (what any analysis pays).

For the 20-trial study it also measures matplotlib's floor: the CPU time of saving each
of the report's figures a second time, unchanged, right after its first save (no artist
made, no data, the same pixels). No drawing of these figures can cost less; with the
start-up imports and the analysis it bounds what two cores can do, however the work is
spread over them.
"""
import io
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from shiphandling.analysis.helmsman.trial import analyze_trial
from benchmarks.common import ONE_TRIAL_PROTOCOL as PROTOCOL
from shiphandling.experiments import kinds
from shiphandling.experiments.batch import batch_specs, one_blas_thread, participant_ids, run_batch
from shiphandling.experiments.protocol import load_protocol
from shiphandling.experiments.trial_log import read_trial

ROOT = Path(__file__).resolve().parents[1]
ANALYSIS_TARGET_S = 0.1
"""s: issue 32's "the analysis of one 20-minute trial stays about 0.1 s" (the earlier
target was 0.2 s)."""


def cli_seconds(*args) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, str(ROOT / "main.py"), *map(str, args)], check=True,
                   stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


REPORT_IMPORTS = ("import shiphandling.main, shiphandling.experiments.analyze, "
                  "shiphandling.analysis.helmsman.trial, shiphandling.analysis.helmsman.figures, "
                  "matplotlib.backends.backend_agg")
"""What ``analyze --report`` of a course study imports before it can analyse or draw."""


def import_seconds() -> float:
    """Start-up: a fresh interpreter importing :data:`REPORT_IMPORTS` (median of 3)."""
    code = f"import time; t = time.perf_counter(); {REPORT_IMPORTS}; print(time.perf_counter() - t)"
    runs = [float(subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True,
                                 capture_output=True, text=True).stdout) for _ in range(3)]
    return sorted(runs)[1]


def drawing_floor(study: Path, report_dir: Path) -> tuple[float, float, float, int]:
    """(analysis CPU s, drawing CPU s, floor CPU s, figures) of an in-process report of
    ``study``: the floor is the CPU time of saving each figure again, unchanged, right
    after its first save (module docstring)."""
    from matplotlib.figure import Figure

    from shiphandling.experiments.analyze import analyze_paths

    analyze_paths([study], catalogue=False, workers=1)              # warm-up
    c0 = time.process_time()
    analyze_paths([study], catalogue=False, workers=1)
    analysis = time.process_time() - c0
    first_save = Figure.savefig
    again = []

    def save_twice(fig, fname, **kw):
        out = first_save(fig, fname, **kw)
        t0 = time.process_time()
        first_save(fig, io.BytesIO(), format=Path(fname).suffix.lstrip("."), **kw)
        again.append(time.process_time() - t0)
        return out

    Figure.savefig = save_twice
    try:
        c0 = time.process_time()
        analyze_paths([study], report_dir=report_dir, catalogue=False, workers=1)
        total = time.process_time() - c0 - sum(again)
    finally:
        Figure.savefig = first_save
    return analysis, total - analysis, sum(again), len(again)



def trust_tests_seconds(frame, spec, n: int = 10) -> list[tuple[str, float]]:
    """Per-trial seconds of the tests that decide whether the loop measures are trusted
    (issue 32): linearity and stationarity, and the local estimate of the loop at the
    crossover, on the analysed part of the log."""
    from shiphandling.analysis.helmsman.linearity import linearity_test
    from shiphandling.analysis.helmsman.local_loop import local_loop
    from shiphandling.analysis.helmsman.stationarity import stationarity_test

    part = frame[frame["t_s"] >= spec.run_in_s]
    i = part["disturbance_radps"].to_numpy()
    e = np.radians(part["heading_error_deg"].to_numpy())
    d = part["helm_cmd_rad"].to_numpy()
    out = []
    for name, fn in (("linearity", lambda: linearity_test(e, d, spec.dt)),
                     ("stationarity", lambda: stationarity_test(i, e, d, spec.dt)),
                     ("local loop estimate", lambda: local_loop(i, e, d, spec.dt, spec.ship,
                                                                0.15, 30.0))):
        fn()
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        out.append((name, (time.perf_counter() - t0) / n))
    return out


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
        verdict = "meets" if t_an <= ANALYSIS_TARGET_S else "misses"
        print(f"20-min 20 Hz log ({len(log.frame)} samples): read {t_read:.3f} s (baseline), "
              f"full analysis {t_an:.3f} s per trial, {t_an / t_read:.1f}x the read "
              f"({verdict} issue 32's about {ANALYSIS_TARGET_S:g} s), "
              f"crossover {a.loop.crossover_rad_s:.3f} rad/s")
        print("  of which " + ", ".join(f"{name} {seconds:.3f} s" for name, seconds
                                        in trust_tests_seconds(log.frame, spec)))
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
            if n == 20:
                floor_line(study, tmp / "floor")


def floor_line(study: Path, report_dir: Path) -> None:
    """What 5 s on two cores leaves for drawing, against what drawing costs and against
    matplotlib's floor (module docstring)."""
    with one_blas_thread():
        analysis, drawing, floor, figures = drawing_floor(study, report_dir)
    start = import_seconds()
    budget = 2 * (5 - start) - analysis
    print(f"  in one process: analysis {analysis:.1f} s CPU, drawing the {figures} figures "
          f"{drawing:.1f} s CPU; saving each again unchanged (matplotlib's floor) "
          f"{floor:.1f} s CPU ({1000 * floor / figures:.0f} ms a figure)")
    print(f"  start-up {start:.1f} s: 5 s on two cores leaves at most 2 x (5 - {start:.1f}) - "
          f"{analysis:.1f} = {budget:.1f} s CPU for drawing, against {drawing:.1f} s now and "
          f"{floor:.1f} s for the same pixels saved again")


if __name__ == "__main__":
    main()
