"""Many virtual trials in parallel: local processes or a Dask cluster.

Every task is one trial spec run by :func:`experiments.lifecycle.run_trial` into the
same study folder layout and catalogue as a single run; a failing trial is reported
and the others go on. Rerunning skips trials already complete (resume after a kill);
a trial another process is writing is reported ``busy`` and left alone. Local workers
die with the batch (experiments.workers). The study folder is made absolute before
tasks are sent, so Dask workers write where the client expects, provided they see the
same file system at the same path.
"""

from __future__ import annotations

import multiprocessing
import os
import zlib
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path

from specs.identity import MAX_PARTICIPANTS

from . import kinds
from .checks import ProtocolError
from .lifecycle import run_trial
from .progress import Progress
from .protocol import Study
from .workers import init_worker, stop_workers

__all__ = ["participant_ids", "batch_specs", "run_batch", "run_spec_dict", "SINGLE_THREAD_ENV",
           "MAX_PARTICIPANTS", "check_operators"]

SINGLE_THREAD_ENV = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""Environment for worker processes: one BLAS thread each. Without it the workers'
BLAS thread pools oversubscribe the cores (measured here: 2 workers gave 1.5x
instead of 2x). Pass it to Dask workers too (``LocalCluster(env=...)``)."""


@contextmanager
def _env(values: dict):
    """Set environment variables not already set, for child processes started inside."""
    added = {k: v for k, v in values.items() if k not in os.environ}
    os.environ.update(added)
    try:
        yield
    finally:
        for k in added:
            os.environ.pop(k, None)


def participant_ids(n: int) -> list[str]:
    """P001, P002, ... (1 <= n <= MAX_PARTICIPANTS)."""
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_PARTICIPANTS:
        raise ValueError(f"--participants must be a whole number from 1 to "
                         f"{MAX_PARTICIPANTS}, got {n!r}")
    return [f"P{i:03d}" for i in range(1, n + 1)]


def batch_specs(study: Study, participants: list[str], operator: dict | None = None,
                vary_seed: bool = False, seed: int | None = None) -> list:
    """Every participant's trials. ``operator`` (a ``[virtual]`` table) replaces the
    virtual operator of the trials whose kind takes one (course keeping);
    ``vary_seed`` gives each participant its own disturbance
    seed per trial instead of the shared one,
    e.g. to compare allocators over many gust realisations. The new seed is a CRC32
    of the trial's own seed and the participant, so trials that share a seed in the
    protocol (a paired comparison) still share it for each participant. ``seed``
    replaces every trial's seed (``simulate --seed``)."""
    specs = []
    for p in participants:
        for s in study.trials_for(p):
            if operator is not None:
                s = kinds.kind_of(s).with_operator(s, operator)
            if seed is not None:
                s = replace(s, seed=seed)
            if vary_seed:
                s = replace(s, seed=zlib.crc32(f"{s.seed}/{p}".encode()))
            specs.append(s)
    check_operators(study, specs)
    return specs


def check_operators(study: Study, specs: list) -> None:
    """ProtocolError (naming the file, block, trial and the operator) unless every
    spec's virtual operator can be built, e.g. a ship that no PD helmsman can steer;
    checked before the first trial is written."""
    seen = set()
    for s in specs:
        probe = replace(s, participant="check", seed=0)
        fp = repr(probe.to_dict())
        if fp in seen:
            continue
        seen.add(fp)
        try:
            kinds.kind_of(s).virtual_operator(probe)
        except ValueError as exc:
            raise ProtocolError(f"protocol {str(study.path)!r} block {s.block!r} trial "
                                f"{s.trial!r}: its virtual operator cannot steer it: {exc}"
                                ) from None


def run_spec_dict(spec_dict: dict, study_dir: str, rerun_changed: bool = False,
                  wait_s: float = 0.0) -> dict:
    """Worker entry point (picklable): run one trial, never raise."""
    try:
        return run_trial(kinds.spec_from_dict(spec_dict), Path(study_dir), None, rerun_changed,
                         wait_s)
    except Exception as exc:  # reported per trial; the batch goes on
        return {"key": spec_dict.get("participant", "?") + "/" + spec_dict.get("trial", "?"),
                "status": "failed", "error": f"{type(exc).__name__}: {exc}"}


def run_batch(specs: list, study_dir: Path, workers: int = 1,
              scheduler: str | None = None, progress: bool = True, rerun_changed: bool = False,
              wait_s: float = 0.0) -> list[dict]:
    """Run ``specs`` with ``workers`` local processes, or on the Dask scheduler at
    ``scheduler`` (an address such as tcp://127.0.0.1:8786, or a Client/LocalCluster
    object). Returns the per-trial summaries in completion order."""
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 256:
        raise ValueError(f"--workers must be a whole number from 1 to 256, got {workers!r}")
    study_dir = Path(study_dir).resolve()
    study_dir.mkdir(parents=True, exist_ok=True)
    dicts = [s.to_dict() for s in specs]
    bar = Progress(len(dicts)) if progress else None
    results = []

    def done(r):
        results.append(r)
        if bar:
            bar.advance(r.get("status") == "complete")

    if scheduler is not None:
        from dask.distributed import Client
        from dask.distributed import as_completed as dask_completed

        client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
        try:
            futures = client.map(run_spec_dict, dicts, study_dir=str(study_dir),
                                 rerun_changed=rerun_changed, wait_s=wait_s, pure=False)
            by_future = {f.key: d for f, d in zip(futures, dicts)}
            for fut in dask_completed(futures):
                try:
                    done(fut.result())
                except Exception as exc:   # the task could not run there at all
                    d = by_future.get(fut.key, {})
                    done({"key": f"{d.get('participant', '?')}/{d.get('trial', '?')}",
                          "status": "failed",
                          "error": f"on the Dask cluster: {type(exc).__name__}: "
                                   f"{str(exc).splitlines()[0] if str(exc) else ''}"})
        finally:
            if client is not scheduler:
                client.close()
    elif workers == 1:
        for d in dicts:
            done(run_spec_dict(d, str(study_dir), rerun_changed, wait_s))
    else:
        ctx = multiprocessing.get_context("spawn")   # fresh interpreters see the env
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=init_worker)
        try:
            with _env(SINGLE_THREAD_ENV):    # workers are spawned by submit: inside
                futs = [pool.submit(run_spec_dict, d, str(study_dir), rerun_changed, wait_s)
                        for d in dicts]
            for f in as_completed(futs):
                done(f.result())
        except BaseException:
            stop_workers(pool)
            raise
        pool.shutdown()
    if bar:
        bar.close()
    return results
