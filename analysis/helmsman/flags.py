"""The quality flags a course-keeping trial's analysis can raise
(analysis.helmsman.trial.TrialAnalysis.flag), each with what it means. No numpy here:
the export's columns (``flag_<code>``, experiments.export_fields) and the command line
read it. ``TrialAnalysis.flag`` refuses a code that is not in the table, so a new flag
cannot reach a trial's JSON without a column and words of its own."""

from __future__ import annotations

__all__ = ["QUALITY_FLAGS", "PREDICTION_FLAGS", "NEED_EXTRAPOLATION_DEG", "IMPRECISE_HALF_WIDTH",
           "RMS_SPREAD_UNCERTAIN"]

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

NEED_EXTRAPOLATION_DEG = 5.0
"""deg: a prediction whose ship needs this much more (or less) lead than any ship the
participant's model was fitted on is ``need_extrapolated``."""

IMPRECISE_HALF_WIDTH = {"crossover_rad_s": 0.20, "phase_margin_deg": 5.0,
                        "helmsman_lead_deg": 5.0}
"""Half-widths of a prediction's 95 % interval beyond which it is ``prediction_imprecise``
(relative for the crossover). The margin's and lead's are issue 36's 5-deg target itself:
an interval wider than the target cannot promise it. On docs/prediction.md's measurement,
with the local estimate's intervals of issue 32 and the participant model's own error
(MODEL_ERROR_SD_DEG), one of 117 unflagged predictions missed the target (5.3 deg, its
interval holding the truth), and none of 34 on the held-out population and seas. (Until 2026-12-24 it was +-8 deg, set on trial
intervals about twice as wide as the seed-to-seed spread.)"""

RMS_SPREAD_UNCERTAIN = 5.0
"""A prediction whose rms heading error's 97.5 % point exceeds this multiple of its 2.5 %
point is ``outcome_uncertain``. Chosen on docs/prediction.md's measurement: the two
unflagged rms predictions off by more than 20 % (52 % and 34 %) spanned factors of 23 and
7, the 40 within 20 % at most 5; on the held-out run the one miss (49 %) spanned 13. With
the trial intervals since late 2026-12-24 one miss (24.7 %, narrow swell) spans 3.5, and a
prediction within 14 % spans 4.9: no factor separates them (docs/prediction.md)."""

PREDICTION_FLAGS = {  # experiments.prediction raises these (docs/prediction.md)
    "lead_beyond_shown": "the ship asks for more lead than the participant ever showed and "
                         "their lead limit was not reached in any trial: the prediction rests "
                         "on the model's assumed range for it (up to 60 deg, ch. 2.3.2)",
    "margin_not_shown": "no trial showed the participant below their lead limit, so the margin "
                        "they aim at is unknown, and this ship would be steered below the limit",
    "need_extrapolated": "the ship needs a lead outside the range of the ships the model was "
                         f"fitted on (by more than {NEED_EXTRAPOLATION_DEG:g} deg)",
    "outcome_uncertain": "between 5 and 95 % of the predicted trials lose control, or their rms "
                         "heading errors span more than a factor of 5 (some come close to "
                         "losing it): the rms heading error's median says little",
    "remnant_uncertain": "the participant's remnant, read from the McRuer fit's residual, has "
                         "its corner inside the operator's band (below 1 rad/s), where the "
                         "residual also holds what the fit misses: the predicted rms heading "
                         "error may be too high",
    "prediction_imprecise": "the crossover's interval is wider than +-20 %, or the margin's or "
                            "lead's than +-5 deg: the participant's trials do not pin the model "
                            "down (few identified trials, wide intervals); read the interval, "
                            "not the median",
}
