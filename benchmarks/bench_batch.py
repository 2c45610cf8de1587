"""Batch of virtual trials: trials per second, locally with 1 and 2 workers and on a
Dask LocalCluster (2 workers), against running the same trials one by one in a loop.

200 ten-minute trials (A10-10, heavy sea, McRuer helmsman, dt 0.05 s) by default;
set BENCH_BATCH_TRIALS to change the count.
"""
import os
import tempfile
import time
from pathlib import Path

from benchmarks.common import ONE_TRIAL_PROTOCOL as PROTOCOL
from experiments.batch import SINGLE_THREAD_ENV, batch_specs, participant_ids, run_batch
from experiments.protocol import load_protocol
from experiments.runner import run_trial


def main():
    n = int(os.environ.get("BENCH_BATCH_TRIALS", "200"))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "p.toml").write_text(PROTOCOL.format(duration=600.0))
        specs = batch_specs(load_protocol(tmp / "p.toml"), participant_ids(n))
        t0 = time.perf_counter()
        for s in specs:
            run_trial(s, tmp / "loop")
        t_loop = time.perf_counter() - t0
        print(f"{n} trials of 600 s ({specs[0].n_steps} steps each)")
        print(f"baseline one-by-one loop:   {t_loop:7.1f} s  {n / t_loop:6.2f} trials/s")
        runs = [("local, 1 worker", dict(workers=1)), ("local, 2 workers", dict(workers=2))]
        for label, kw in runs:
            t0 = time.perf_counter()
            run_batch(specs, tmp / label.replace(" ", "").replace(",", ""), progress=False, **kw)
            t = time.perf_counter() - t0
            print(f"{label:26s} {t:7.1f} s  {n / t:6.2f} trials/s  ratio {t_loop / t:5.2f}x")
        from dask.distributed import LocalCluster

        t0 = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None, env=SINGLE_THREAD_ENV) as cluster:
            t_up = time.perf_counter() - t0
            run_batch(specs, tmp / "dask", scheduler=cluster.scheduler_address, progress=False)
        t = time.perf_counter() - t0
        print(f"{'Dask LocalCluster, 2 wkr':26s} {t:7.1f} s  {n / t:6.2f} trials/s  ratio "
              f"{t_loop / t:5.2f}x  (includes {t_up:.1f} s cluster start)")


if __name__ == "__main__":
    main()
