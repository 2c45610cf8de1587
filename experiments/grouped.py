"""Virtual trials run in groups on the batched core, through the one life cycle.

``simulate`` and ``batch`` hand their specs here. Trials whose kind can run them
together (``TrialKind.batch_key``: course keeping with a PD, McRuer, autopilot or
human-limited helmsman) and that share the key (dt and length) are run
:data:`GROUP_SIZE` at a time; the rest run one by one (experiments.trial_run.run_trial).

A group goes through the life cycle of experiments.lifecycle trial by trial: each is
claimed (locked; skipped when complete; moved aside when unfinished), opened (sidecar
``running``, CSV header, indexed), then the group is stepped together and each log is
written in one formatted block and finalised (complete, indexed, unlocked; Ctrl-C and
SIGTERM wait until the group's logs are written: experiments.held_signals). The CSV
bytes are those the trial writes alone (tests/test_batched_trials.py). The crash-safety
rule holds: until its log is finalised a trial's sidecar says ``running`` under its
lock, so a killed group leaves every unfinished trial recognisably incomplete, and
the next run moves it aside and runs it again. A spec that contradicts a complete log
(SpecChanged) stops the run where the one-by-one path would: the trials before it in
the group are run, then the error is raised.

:func:`score_specs` runs trials without logs (scores only, ``--scores-only``).
"""

from __future__ import annotations

from . import kinds
from .group_size import GROUP_SIZE, LOG_STEP_BUDGET, MAX_GROUP_SIZE, SCORE_GROUP_SIZE
from .held_signals import held_signals
from .lifecycle import SpecChanged, TrialLifecycle
from .trial_run import TrialRun, failed_outcome, run_trial

__all__ = ["GROUP_SIZE", "MAX_GROUP_SIZE", "SCORE_GROUP_SIZE", "plan", "iter_specs", "run_specs", "run_group",
           "score_specs", "check_scores_only"]



def _key(spec):
    k = kinds.kind_of(spec)
    key = k.batch_key(spec)
    return None if key is None else (k.name, key)


def plan(specs: list, size: int = GROUP_SIZE, parts: int = 1,
         step_budget: int | None = LOG_STEP_BUDGET) -> list[list[int]]:
    """Indices of ``specs`` in runs: trials that share a batch key in groups of at most
    ``size`` trials and ``step_budget`` trial-steps (None: no bound; in order of first
    appearance), split evenly and into a multiple of ``parts`` groups where there are
    enough trials (so ``parts`` workers get equal shares), and one-trial runs for the
    rest."""
    keyed: dict = {}
    order: list = []
    for i, spec in enumerate(specs):
        key = _key(spec)
        if key is None:
            order.append([i])
            continue
        if key not in keyed:
            keyed[key] = []
            order.append(keyed[key])
        keyed[key].append(i)
    runs: list[list[int]] = []
    for members in order:
        m = len(members)
        cap = size
        if step_budget is not None and m > 1:
            cap = max(1, min(size, step_budget // max(1, specs[members[0]].n_steps)))
        groups = -(-m // cap)
        if m >= parts > 1:
            groups = -(-max(groups, parts) // parts) * parts
        groups = min(groups, m)
        bounds = [round(g * m / groups) for g in range(groups + 1)]
        runs += [members[a:b] for a, b in zip(bounds, bounds[1:])]
    return runs


def iter_specs(specs: list, study_dir, rerun_changed: bool = False, wait_s: float = 0.0,
               size: int = GROUP_SIZE, stop_on_change: bool = True):
    """Run ``specs`` into ``study_dir`` (grouped where possible), yielding
    ``(index, summary)`` as each trial finishes; summaries as
    experiments.trial_run.run_trial returns them. ``stop_on_change=False`` reports a
    SpecChanged trial as ``failed`` and goes on (``batch``); True raises it (``simulate``)."""
    for run in plan(specs, size):
        results = run_group([specs[i] for i in run], study_dir, rerun_changed, wait_s,
                            stop_on_change)
        for i, r in zip(run, results):
            yield i, r


def run_specs(specs: list, study_dir, rerun_changed: bool = False, wait_s: float = 0.0,
              size: int = GROUP_SIZE, stop_on_change: bool = True) -> list[dict]:
    """:func:`iter_specs`, the summaries in spec order."""
    results: list = [None] * len(specs)
    for i, r in iter_specs(specs, study_dir, rerun_changed, wait_s, size, stop_on_change):
        results[i] = r
    return results


def run_group(specs: list, study_dir, rerun_changed: bool = False, wait_s: float = 0.0,
              stop_on_change: bool = True) -> list[dict]:
    """Run trials that share a batch key together (one spec: alone); summaries in
    order (module docstring; ``stop_on_change`` as :func:`iter_specs`)."""
    if len(specs) == 1 or _key(specs[0]) is None:
        out = []
        for s in specs:
            try:
                out.append(run_trial(s, study_dir, rerun_changed=rerun_changed, wait_s=wait_s))
            except SpecChanged as exc:
                if stop_on_change:
                    raise
                out.append(failed_outcome(s, exc).to_dict())
        return out
    results: list = [None] * len(specs)
    claimed, stop = [], None
    for j, spec in enumerate(specs):
        run = TrialRun(TrialLifecycle(study_dir, rerun_changed, wait_s), spec)
        try:
            early = run.claim()
        except SpecChanged as exc:
            if not stop_on_change:
                results[j] = failed_outcome(spec, exc).to_dict()
                continue
            stop = exc
            break
        if early is not None:            # busy, or complete already
            results[j] = early.to_dict()
            continue
        claimed.append((j, run))
    if claimed:
        _run_claimed(claimed, results, raise_errors=stop_on_change)
    if stop is not None:
        raise stop
    return results


def _run_claimed(claimed: list, results: list, raise_errors: bool) -> None:
    """Open, step together, write and finish the claimed trials. A log that cannot be
    written fails its own trial only: the others are written, then the first such error
    is raised (``raise_errors``) or reported as that trial's ``failed`` summary."""
    opened = []
    try:
        for j, run in claimed:
            run.open()
            opened.append((j, run))
    except BaseException:
        for _, run in opened:
            run.abort("another trial of its group could not be opened")
        for _, run in claimed[len(opened):]:
            run.release()
        raise
    sessions = [run.session for _, run in opened]
    kind = kinds.kind_of(sessions[0].spec)
    try:
        blocks = kind.run_together(sessions)
    except BaseException as exc:
        for _, run in opened:
            run.abort(f"{type(exc).__name__}: {exc}")
        raise
    first_error = None
    with held_signals():        # every computed trial written, then Ctrl-C acts
        for (j, run), block in zip(opened, blocks):
            try:
                run.session.writer.write_block(block)
                run.session.k = run.spec.n_steps
                results[j] = run.finish("complete").to_dict()
            except Exception as exc:            # this trial's log could not be written
                first_error = first_error or exc
                results[j] = failed_outcome(run.spec, exc).to_dict()
    if first_error is not None and raise_errors:
        raise first_error


def check_scores_only(specs: list) -> None:
    """ValueError naming the first trial that cannot run without a log."""
    for s in specs:
        if _key(s) is None:
            raise ValueError(f"trial {s.key}: --scores-only runs trials on the batched core "
                             "without logs, and this trial's helmsman has no batched form "
                             "(course keeping with a PD, McRuer, human-limited helmsman or an "
                             "autopilot without weather adjust can)")


def score_specs(specs: list, size: int = SCORE_GROUP_SIZE, tolerance_deg: float = 2.0
                ) -> list[dict]:
    """Scores of ``specs`` without logs: one dict per spec (in order) with its identity
    (key, participant, block, trial, kind and the kind's catalogue fields) and the
    kind's scores (``TrialKind.score_together``). Every spec must be batchable."""
    check_scores_only(specs)
    rows: list = [None] * len(specs)
    for run in plan(specs, size, step_budget=None):
        group = [specs[i] for i in run]
        kind = kinds.kind_of(group[0])
        for i, spec, scores in zip(run, group, kind.score_together(group, tolerance_deg)):
            rows[i] = {"key": spec.key, "participant": spec.participant, "block": spec.block,
                       "sequence": spec.sequence, "trial": spec.trial, "kind": spec.kind,
                       **kinds.catalogue_fields(spec), "seed": spec.seed, **scores}
    return rows
