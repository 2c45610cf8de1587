"""Which trials' loop measures (crossover, phase margin, lead) a study's statistics use.

A trial flagged as not identifiable (``EXCLUDING_FLAGS``, the flags of
analysis.helmsman.trial: nonlinear, time-varying, too short, crossover outside or at the
edge of the band, no bounded interval, a loop the local estimate does not identify, an
impossible value) or without a crossover is left
out of them, with the reason; its scores still count. ``include_flagged`` (``analyze
--include-flagged FLAG``) lets chosen flags in; a loop withheld for them then enters with
its values as measured. No numpy here: the command line's parser lists the flags. Used by the study statistics (study_stats), the terminal summary
(study_summary) and each trial's JSON (``excluded_from_study``).
"""

from __future__ import annotations

import math

__all__ = ["LOOP_MEASURES", "EXCLUDING_FLAGS", "INCLUDABLE_FLAGS", "WITHHOLDING_FLAGS",
           "NO_CROSSOVER", "exclusion_reason", "loop_values"]

LOOP_MEASURES = ("crossover_rad_s", "phase_margin_deg", "helmsman_lead_deg")
"""The measures the inclusion rule applies to."""

EXCLUDING_FLAGS = ("nonlinear", "time_varying", "trial_too_short", "crossover_below_band",
                   "crossover_above_band", "crossover_at_band_edge", "interval_unbounded",
                   "loop_unidentified", "implausible_loop")
"""Flags (analysis.helmsman.trial) that leave a trial out of the loop measures."""
INCLUDABLE_FLAGS = tuple(f for f in EXCLUDING_FLAGS if f != "implausible_loop")
"""What ``--include-flagged`` accepts (a margin beyond +-180 deg never enters)."""
NO_CROSSOVER = "no_crossover"


def _finite(v) -> bool:
    return isinstance(v, (int, float)) and math.isfinite(v)


def exclusion_reason(d: dict, include_flagged=()) -> str | None:
    """Why a trial's loop measures are left out of the study statistics (an
    EXCLUDING_FLAGS code, or ``no_crossover``), or None when they count. ``d`` is the
    trial's ``to_dict``; flags in ``include_flagged`` do not exclude."""
    flags = d.get("flags") or ()
    for flag in EXCLUDING_FLAGS:
        if flag in flags and flag not in include_flagged:
            return flag
    if not _finite(loop_values(d, include_flagged)["crossover_rad_s"]):
        return NO_CROSSOVER
    return None


WITHHOLDING_FLAGS = ("nonlinear", "interval_unbounded", "loop_unidentified")
"""Flags for which analysis.helmsman.trial withholds the loop that ``include_flagged`` can
let in (with the values as measured); an impossible value (``implausible_loop``) never
enters."""


def loop_values(d: dict, include_flagged) -> dict:
    """The loop measures a trial brings: as reported, or, when they were withheld only
    for flags the rule lets in, as measured."""
    flags = set(d.get("flags") or ())
    measured = d.get("loop_as_measured")
    withholding = flags & set(WITHHOLDING_FLAGS)
    if d.get("withheld") and measured and withholding and "implausible_loop" not in flags \
            and withholding <= set(include_flagged):
        return {m: measured.get(m) for m in LOOP_MEASURES}
    return {m: d.get(m) for m in LOOP_MEASURES}
