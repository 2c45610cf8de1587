"""Virtual trials: trials per second with CSV logs (grouped on the batched core, 1 and 2
local workers, Dask LocalCluster with 2 workers) and without logs (``--scores-only``),
against the one-by-one loop of the trial life cycle (what ``simulate`` and ``batch`` did
before trials were grouped, and still do with ``--group-size 1``).

Ten-minute trials (A10-10, heavy sea, McRuer helmsman, dt 0.05 s: 12,000 steps).
BENCH_BATCH_TRIALS (default 200) trials with logs; the baseline loop runs the first
BENCH_BATCH_BASELINE (default 40) of them; BENCH_BATCH_SCORES (default 4,000) trials
scores-only. CPU time is this process's (1 worker: it should equal the wall time; idle
BLAS threads spinning on the other core would add to it).
Targets (issue 21): 1 worker with logs >= 12 trials/s (3x the loop); scores only >= 500
trials/s on 2 cores.
"""
import os
import tempfile
import time
from pathlib import Path

from benchmarks.common import ONE_TRIAL_PROTOCOL as PROTOCOL
from shiphandling.experiments.batch import (
    SINGLE_THREAD_ENV,
    batch_specs,
    participant_ids,
    run_batch,
    run_scores,
)
from shiphandling.experiments.trial_run import run_trial
from shiphandling.experiments.protocol import load_protocol


def timed(fn):
    t0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - t0, time.process_time() - c0


def main():
    n = int(os.environ.get("BENCH_BATCH_TRIALS", "200"))
    n_base = min(n, int(os.environ.get("BENCH_BATCH_BASELINE", "40")))
    n_scores = int(os.environ.get("BENCH_BATCH_SCORES", "4000"))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "p.toml").write_text(PROTOCOL.format(duration=600.0))
        study = load_protocol(tmp / "p.toml")
        specs = batch_specs(study, participant_ids(max(n, n_scores)))
        logged = specs[:n]
        print(f"trials of 600 s ({specs[0].n_steps} steps each)")
        wall, cpu = timed(lambda: [run_trial(s, tmp / "loop") for s in logged[:n_base]])
        base = n_base / wall
        print(f"baseline one-by-one loop, {n_base} trials: {base:6.2f} trials/s "
              f"(CPU {cpu / wall:.2f}x wall)")
        runs = [("1 worker", dict(workers=1)), ("2 local workers", dict(workers=2))]
        for label, kw in runs:
            out = tmp / label.replace(" ", "")
            wall, cpu = timed(lambda: run_batch(logged, out, progress=False, **kw))
            rate = n / wall
            verdict = (f"; {'meets' if rate >= 12 else 'misses'} >= 12/s"
                       if kw["workers"] == 1 else "")
            print(f"with logs, {label:16s} {n} trials: {wall:6.1f} s, {rate:6.2f} trials/s, "
                  f"{rate / base:5.2f}x the loop (this process's CPU {cpu / wall:.2f}x wall"
                  f"{verdict})")
        from dask.distributed import LocalCluster

        t0 = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None, env=SINGLE_THREAD_ENV) as cluster:
            t_up = time.perf_counter() - t0
            run_batch(logged, tmp / "dask", scheduler=cluster.scheduler_address, progress=False)
        wall = time.perf_counter() - t0
        print(f"with logs, Dask LocalCluster 2 workers: {n / wall:6.2f} trials/s, "
              f"{n / wall / base:5.2f}x the loop (includes {t_up:.1f} s cluster start)")
        scored = specs[:n_scores]
        wall, _ = timed(lambda: run_scores(scored, tmp / "scores", workers=2, progress=False))
        rate = n_scores / wall
        print(f"scores only, 2 local workers, {n_scores} trials: {wall:6.1f} s, {rate:7.1f} "
              f"trials/s, {rate / base:5.0f}x the loop ({'meets' if rate >= 500 else 'misses'}"
              f" >= 500/s)")


if __name__ == "__main__":
    main()
