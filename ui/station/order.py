"""The order of a participant's trials at the station: which trial comes next (trials
complete already are passed, and trials that cannot be run here are said on the ready
screen), the experimenter's rerun choice for a trial started before, a practice trial
done once more, a trial skipped."""

from __future__ import annotations

import zlib
from dataclasses import replace

from .context import StationContext
from .states import State

__all__ = ["skip_complete", "next_state", "choose_rerun", "repeat_practice", "skip_trial"]

SKIPPED = {"changed": "was recorded earlier from another spec: skipped (restart with "
                      "--rerun-changed to run it again)",
           "busy": "is being recorded by another process: skipped"}


def skip_complete(ctx: StationContext) -> None:
    """Move past trials that are complete already (or cannot be run here: their log was
    made from another spec, or another process is writing them; said in ``message``)."""
    while ctx.spec is not None:
        state = ctx.life.peek(ctx.spec)
        if state in ("run", "rerun"):
            return
        if state in SKIPPED:
            ctx.message = f"{ctx.label()} {SKIPPED[state]}"
        ctx.index += 1


def next_state(ctx: StationContext) -> State:
    """READY for the next trial, the experimenter's RERUN choice first when it was
    started before, or END."""
    skip_complete(ctx)
    if ctx.spec is None:
        return State.END
    return State.RERUN if ctx.life.peek(ctx.spec) == "rerun" else State.READY


def choose_rerun(ctx: StationContext, new_seed: bool) -> dict:
    """The sidecar's ``rerun`` record for running the next trial again, with the same
    disturbance or a new one (its seed derived from the earlier attempt and logged)."""
    spec = ctx.spec
    prev = ctx.life.previous(spec) or {}
    meta = {"rerun": {"previous_status": prev.get("status", "unknown"),
                      "previous_samples": prev.get("n_samples"),
                      "disturbance": "new" if new_seed else "same",
                      "previous_seed": spec.seed}}
    if new_seed:
        seed = zlib.crc32(f"{spec.seed}/rerun/{prev.get('start_utc', '')}".encode())
        ctx.specs[ctx.index] = replace(spec, seed=seed)
        meta["rerun"]["seed"] = seed
    return meta


def repeat_practice(ctx: StationContext) -> bool:
    """R on the ready screen after a practice trial: insert it once more (a trial of its
    own, ``NAME-repeatN``, same disturbance); False when the last trial was no practice."""
    done = ctx.last_finished
    if done is None or not done.practice:
        return False
    base = done.trial.split("-repeat")[0]
    n = sum(1 for s in ctx.specs if s.trial.startswith(base + "-repeat")) + 1
    ctx.specs.insert(ctx.index, replace(done, trial=f"{base}-repeat{n}"))
    ctx.last_finished = None
    ctx.message = "the practice trial will be repeated"
    return True


def skip_trial(ctx: StationContext) -> None:
    """ESC at the rerun choice: the experimenter skips the trial."""
    ctx.message = f"{ctx.label()} skipped by the experimenter"
    ctx.index += 1
