"""Many virtual trials in parallel: local processes or a Dask cluster.

Every task is a run of trial specs (experiments.grouped.plan: up to GROUP_SIZE trials
that can step together on the batched core, or one trial) run through the one life
cycle into the same study folder layout and catalogue as a single run; a failing
trial is reported and the others go on. Every worker, and the batch itself with one
worker, uses one BLAS thread (threadpoolctl). Rerunning skips trials already complete (resume after a kill);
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
from functools import partial
from pathlib import Path

from shiphandling.specs.identity import MAX_PARTICIPANTS, check_path_lengths, trial_key

from . import kinds
from .checks import ProtocolError
from .grouped import (
    GROUP_SIZE,
    MAX_GROUP_SIZE,
    SCORE_GROUP_SIZE,
    check_scores_only,
    plan,
    run_group,
    score_specs,
)
from .progress import Progress
from .protocol import Study
from .workers import init_worker, stop_workers, worker_task

__all__ = ["simulate_specs", "participant_ids", "batch_specs", "run_batch", "run_spec_dicts", "SINGLE_THREAD_ENV",
           "MAX_PARTICIPANTS", "check_operators", "one_blas_thread", "run_scores",
           "score_spec_dicts", "check_scores_only", "SCORES"]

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


def one_blas_thread():
    """A context in which numpy's BLAS (and OpenMP) pools use one thread: a worker's
    idle BLAS threads would otherwise spin on the other cores (threadpoolctl)."""
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1)


def simulate_specs(specs: list, out, rerun_changed: bool = False, wait_s: float = 0.0,
                   nmea=None, speed: float = 0.0, group_size: int | None = None,
                   on_result=None) -> list[dict]:
    """Run ``specs`` into ``out`` with their logs: together on the batched core where they
    can (experiments.grouped.iter_specs), else one after another (with ``nmea`` or a
    real-time ``speed`` rows go out as they are made: one by one). ``on_result(i, row)``
    as each trial ends; returns the result rows in spec order. A trial another process
    is writing is reported busy and the others go on."""
    from .grouped import GROUP_SIZE, iter_specs
    from .trial_run import run_trial

    check_path_lengths(out, [s.key for s in specs])      # before anything runs
    if nmea is not None or speed > 0:
        done = ((i, run_trial(s, out, rerun_changed=rerun_changed, wait_s=wait_s, nmea=nmea,
                              speed=speed)) for i, s in enumerate(specs))
    else:
        done = iter_specs(specs, out, rerun_changed, wait_s, group_size or GROUP_SIZE)
    by_index = {}
    with one_blas_thread():
        for i, r in done:
            by_index[i] = r
            if on_result is not None:
                on_result(i, r)
    return [by_index[i] for i in sorted(by_index)]


def run_spec_dicts(spec_dicts: list[dict], study_dir: str, rerun_changed: bool = False,
                   wait_s: float = 0.0) -> list[dict]:
    """Worker entry point (picklable): run one run of trials (experiments.grouped),
    never raise; a trial that could not run is reported ``failed``."""
    try:
        specs = [kinds.spec_from_dict(d) for d in spec_dicts]
    except Exception as exc:
        return [_failed(d, f"{type(exc).__name__}: {exc}") for d in spec_dicts]
    with one_blas_thread():
        try:
            return run_group(specs, Path(study_dir), rerun_changed, wait_s, stop_on_change=False)
        except Exception as exc:  # reported per trial; the batch goes on
            return [_failed(d, f"{type(exc).__name__}: {exc}") for d in spec_dicts]


def _failed(spec_dict: dict, error: str) -> dict:
    """The summary of a trial that could not run, from its spec dict, keyed as the
    catalogue keys it (specs.identity.trial_key)."""
    try:
        key = trial_key(spec_dict["participant"], spec_dict["sequence"], spec_dict["block"],
                        spec_dict["trial"])
    except (KeyError, TypeError, ValueError):
        key = f"{spec_dict.get('participant', '?')}/{spec_dict.get('trial', '?')}"
    return {"key": key, "status": "failed", "error": error}


def _study_folder(path) -> Path:
    """The study folder, made absolute and created; ValueError naming it if it cannot be."""
    path = Path(path).resolve()
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        what = "is a file" if path.is_file() else (exc.strerror or str(exc)).lower()
        raise ValueError(f"--out {str(path)!r}: cannot be the study folder ({what})") from None
    return path


def _check_sizes(workers, group_size) -> None:
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 256:
        raise ValueError(f"--workers must be a whole number from 1 to 256, got {workers!r}")
    if isinstance(group_size, bool) or not isinstance(group_size, int) or not \
            1 <= group_size <= MAX_GROUP_SIZE:
        raise ValueError(f"--group-size must be a whole number from 1 to {MAX_GROUP_SIZE}, "
                         f"got {group_size!r}")


def _execute(fn, dicts: list[dict], runs_for, workers: int, scheduler, done, lost) -> None:
    """Call ``fn(run's spec dicts)`` for every run of ``runs_for(parts)`` (index lists;
    ``parts`` is the number of workers), here, in ``workers`` local processes or on the
    Dask scheduler; ``done(run, result)`` as each finishes, ``lost(run, exc)`` for a Dask
    task that could not run at all."""
    def payload(run):
        return [dicts[i] for i in run]

    if scheduler is not None:
        from dask.distributed import Client
        from dask.distributed import as_completed as dask_completed

        client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
        try:
            runs = runs_for(max(1, sum(client.nthreads().values())))
            futures = client.map(fn, [payload(r) for r in runs], pure=False)
            by_key = {f.key: r for f, r in zip(futures, runs)}
            for fut in dask_completed(futures):
                try:
                    result = fut.result()
                except Exception as exc:   # the task could not run there at all
                    lost(by_key[fut.key], exc)
                    continue
                done(by_key[fut.key], result)
        finally:
            if client is not scheduler:
                client.close()
    elif workers == 1:
        for run in runs_for(1):
            done(run, fn(payload(run)))
    else:
        ctx = multiprocessing.get_context("spawn")   # fresh interpreters see the env
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=init_worker)
        try:
            with _env(SINGLE_THREAD_ENV):    # workers are spawned by submit: inside
                futs = {pool.submit(worker_task, fn, payload(run)): run
                        for run in runs_for(workers)}
            for f in as_completed(futs):
                done(futs[f], f.result())
        except BaseException:
            stop_workers(pool)
            raise
        pool.shutdown()


def run_batch(specs: list, study_dir: Path, workers: int = 1,
              scheduler: str | None = None, progress: bool = True, rerun_changed: bool = False,
              wait_s: float = 0.0, group_size: int = GROUP_SIZE) -> list[dict]:
    """Run ``specs`` with ``workers`` local processes, or on the Dask scheduler at
    ``scheduler`` (an address such as tcp://127.0.0.1:8786, or a Client/LocalCluster
    object), in runs of up to ``group_size`` trials stepped together (1: one by one).
    Returns the per-trial summaries in completion order."""
    _check_sizes(workers, group_size)
    check_path_lengths(study_dir, [s.key for s in specs])     # before anything runs
    study_dir = _study_folder(study_dir)
    dicts = [s.to_dict() for s in specs]
    bar = Progress(len(dicts)) if progress else None
    results = []

    def done(run, rs):
        for r in rs:
            results.append(r)
            if bar:
                bar.advance(r.get("status") == "complete")

    def lost(run, exc):
        why = str(exc).splitlines()[0] if str(exc) else ""
        done(run, [_failed(dicts[i], f"on the Dask cluster: {type(exc).__name__}: {why}")
                   for i in run])

    fn = partial(run_spec_dicts, study_dir=str(study_dir), rerun_changed=rerun_changed,
                 wait_s=wait_s)
    _execute(fn, dicts, lambda parts: plan(specs, group_size, parts), workers, scheduler,
             done, lost)
    if bar:
        bar.close()
    return results


SCORES = "scores.csv"
"""The table ``--scores-only`` writes into the study folder."""


def score_spec_dicts(spec_dicts: list[dict], tolerance_deg: float = 2.0) -> list[dict]:
    """Worker entry point (picklable): scores of one run of trials without logs."""
    specs = [kinds.spec_from_dict(d) for d in spec_dicts]
    with one_blas_thread():
        return score_specs(specs, size=len(specs), tolerance_deg=tolerance_deg)


def run_scores(specs: list, study_dir: Path, workers: int = 1, scheduler=None,
               progress: bool = True, group_size: int = SCORE_GROUP_SIZE) -> tuple[list, Path,
                                                                               Path | None]:
    """Scores of ``specs`` without per-sample logs (experiments.grouped.score_specs),
    locally or on Dask like :func:`run_batch`, written to ``study_dir/scores.csv`` in spec
    order. An earlier table there is kept as ``scores.previous-N.csv``. Returns (rows,
    path, where the earlier table went or None)."""
    import pandas as pd

    check_scores_only(specs)
    _check_sizes(workers, group_size)
    study_dir = _study_folder(study_dir)
    rows: list = [None] * len(specs)
    bar = Progress(len(specs)) if progress else None

    def done(run, got):
        for i, r in zip(run, got):
            rows[i] = r
            if bar:
                bar.advance(True)

    def lost(run, exc):
        raise exc

    _execute(score_spec_dicts, [s.to_dict() for s in specs],
             lambda parts: plan(specs, group_size, parts, step_budget=None), workers,
             scheduler, done, lost)
    if bar:
        bar.close()
    path = study_dir / SCORES
    previous = None
    if path.exists():
        n = 1
        while (study_dir / f"scores.previous-{n}.csv").exists():
            n += 1
        previous = study_dir / f"scores.previous-{n}.csv"
        path.rename(previous)
    tmp = path.with_name(path.name + ".tmp")
    pd.DataFrame(rows).to_csv(tmp, index=False)
    tmp.replace(path)
    return rows, path, previous
