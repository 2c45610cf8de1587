"""The quality flags a course-keeping trial's analysis can raise
(analysis.helmsman.trial.TrialAnalysis.flag), each with what it means. No numpy here:
the export's columns (``flag_<code>``, experiments.export_fields) and the command line
read it. ``TrialAnalysis.flag`` refuses a code that is not in the table, so a new flag
cannot reach a trial's JSON without a column and words of its own."""

from __future__ import annotations

__all__ = ["QUALITY_FLAGS"]

QUALITY_FLAGS = {
    "low_coherence": "coherence of disturbance and helm command under 0.5 at part of the band",
    "high_remnant": "most of the helm command's power is not linearly related to the "
                    "disturbance",
    "nonlinear": "the helmsman does not act as a linear operator (relay, dead band, rate limit, "
                 "...); the loop measures are withheld",
    "time_varying": "the helmsman's gain changed during the trial beyond its uncertainty",
    "trial_too_short": "the trial is too short to resolve the frequencies the loop crosses over at",
    "crossover_below_band": "the loop gain is under 1 at the lowest analysed frequency",
    "crossover_above_band": "the loop gain is over 1 up to the highest analysed frequency",
    "crossover_at_band_edge": "the crossover lies at the edge of the analysed band",
    "crossover_imprecise": "the gain around the crossover is not resolved to +-1 dB",
    "interval_unbounded": "a confidence interval of the loop measures cannot be bounded; "
                          "they are withheld",
    "loop_unidentified": "the local estimate at the crossover does not identify the loop "
                         "(a flat |L|: the helm follows the remnant; or no local crossing); "
                         "the loop measures are withheld",
    "implausible_loop": "a measured margin beyond +-180 deg or a crossover outside the band; "
                        "never reported as a number",
}
"""Flag code -> its meaning (the notes of a trial say it with the figures)."""
