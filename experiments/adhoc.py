"""A one-trial study without a protocol (``simulate --ship --sea``): the study policy
of what such a trial is called, how long its run-in is and who steers it."""

from __future__ import annotations

import math

from shiphandling.shipdata.seas import load_sea
from shiphandling.shipdata.ships import load_ship
from shiphandling.specs.course import TrialSpec
from shiphandling.specs.identity import normalize_participant
from shiphandling.specs.operators import operator_from_table

__all__ = ["single_trial_spec"]


def single_trial_spec(ship: str, sea: str, duration_s: float, seed: int = 0,
                      participant: str = "virtual-1", operator: str | None = None) -> TrialSpec:
    """One course-keeping trial of ``ship`` in ``sea`` (names or TOML paths): study and
    block ``simulate``, run-in min(60 s, 10 % of the trial), a virtual helmsman of kind
    ``operator`` (default McRuer) with tuned gains, device ``virtual``."""
    if not (isinstance(duration_s, (int, float)) and math.isfinite(duration_s) and duration_s > 0):
        raise ValueError(f"--duration must be > 0 s, got {duration_s!r}")
    ship_p, sea_p = load_ship(ship), load_sea(sea)
    return TrialSpec(study="simulate", participant=normalize_participant(participant), block="simulate", sequence=1,
                     trial=f"{ship_p.name}-{sea_p.name}-seed{seed}", ship=ship_p, sea=sea_p,
                     duration_s=duration_s, run_in_s=min(60.0, 0.1 * duration_s), seed=seed,
                     device="virtual",
                     operator=operator_from_table({"kind": operator or "mcruer"}, "--operator"))
