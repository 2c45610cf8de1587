"""Subjective ratings after a trial: the NASA Task Load Index and a handling-qualities
rating of the ship in the form of the Cooper-Harper scale, adapted to steering a ship.
Definitions and scoring only (the station's screens are ui.screens.questionnaire).

NASA-TLX (Hart & Staveland 1988): six scales, each 0-100 in steps of 5; the raw TLX is
their mean. With the optional pairwise comparisons (15 pairs, "which contributed more to
the workload?") each scale's weight is the number of times it was chosen (0-5, summing
to 15) and the weighted TLX is sum(weight x rating) / 15.

Handling qualities (Cooper & Harper 1969, NASA TN D-5153), decision tree adapted to
course keeping: controllable? -> adequate performance with tolerable workload? ->
satisfactory without improvement? -> a rating 1-10 inside the band the answers reach.
"""

from __future__ import annotations

from itertools import combinations

__all__ = ["TLX_SCALES", "TLX_PAIRS", "tlx_scores", "HANDLING_BANDS", "HANDLING_QUESTIONS",
           "handling_band", "check_answers"]

TLX_SCALES = (
    ("mental", "Mental demand", "How mentally demanding was the task?", "Very low", "Very high"),
    ("physical", "Physical demand", "How physically demanding was the task?", "Very low",
     "Very high"),
    ("temporal", "Temporal demand", "How hurried or rushed was the pace of the task?",
     "Very low", "Very high"),
    ("performance", "Performance", "How successful were you in keeping the ship on course?",
     "Perfect", "Failure"),
    ("effort", "Effort", "How hard did you have to work to reach your level of performance?",
     "Very low", "Very high"),
    ("frustration", "Frustration", "How insecure, discouraged, irritated, stressed and "
     "annoyed were you?", "Very low", "Very high"),
)
"""(key, title, question, left anchor, right anchor) of the six TLX scales."""

TLX_PAIRS = tuple(combinations([s[0] for s in TLX_SCALES], 2))
"""The 15 pairwise comparisons of the weighted TLX."""

HANDLING_QUESTIONS = (
    ("controllable", "Could you keep control of the ship's heading?"),
    ("adequate", "Could you keep the ship on course well enough with a tolerable workload?"),
    ("satisfactory", "Was the ship satisfactory to steer without any improvement?"),
)

HANDLING_BANDS = {
    (1, 2, 3): (
        (1, "Excellent, highly desirable: no compensation needed to hold the course"),
        (2, "Good, negligible deficiencies: no compensation needed"),
        (3, "Fair, some mildly unpleasant deficiencies: minimal compensation needed"),
    ),
    (4, 5, 6): (
        (4, "Minor but annoying deficiencies: moderate compensation (anticipating the swing)"),
        (5, "Moderately objectionable deficiencies: considerable compensation needed"),
        (6, "Very objectionable but tolerable: extensive compensation to keep on course"),
    ),
    (7, 8, 9): (
        (7, "Major deficiencies: adequate course keeping not attainable with maximum effort; "
            "control kept"),
        (8, "Major deficiencies: considerable effort just to keep control of the heading"),
        (9, "Major deficiencies: intense effort just to keep control of the heading"),
    ),
    (10,): ((10, "Major deficiencies: control of the heading was lost"),),
}
"""The ratings of each band, with their descriptions (adapted to ship steering)."""


def handling_band(answers: dict) -> tuple[int, ...] | None:
    """The band the tree's yes/no answers reach, or None while a question is open."""
    if "controllable" not in answers:
        return None
    if not answers["controllable"]:
        return (10,)
    if "adequate" not in answers:
        return None
    if not answers["adequate"]:
        return (7, 8, 9)
    if "satisfactory" not in answers:
        return None
    return (1, 2, 3) if answers["satisfactory"] else (4, 5, 6)


def tlx_scores(ratings: dict, choices: list[str] | None = None) -> dict:
    """Raw TLX (mean of the six ratings, 0-100) and, with the 15 pairwise ``choices``
    (the scale chosen in each pair of TLX_PAIRS), the weights and the weighted TLX."""
    keys = [s[0] for s in TLX_SCALES]
    missing = [k for k in keys if k not in ratings]
    if missing:
        raise ValueError(f"TLX ratings missing for {missing}")
    for k in keys:
        v = ratings[k]
        if not (isinstance(v, (int, float)) and 0 <= v <= 100):
            raise ValueError(f"TLX rating {k} must be in 0-100, got {v!r}")
    out = {"ratings": {k: ratings[k] for k in keys},
           "raw": sum(ratings[k] for k in keys) / len(keys)}
    if choices is not None:
        if len(choices) != len(TLX_PAIRS) or any(c not in p for c, p in zip(choices, TLX_PAIRS)):
            raise ValueError("the pairwise choices must name one scale of each of the 15 pairs")
        weights = {k: choices.count(k) for k in keys}
        out.update(weights=weights,
                   weighted=sum(weights[k] * ratings[k] for k in keys) / len(TLX_PAIRS))
    return out


def check_answers(q: dict) -> dict:
    """The questionnaire record of a sidecar as given (ValueError if malformed)."""
    if "tlx" in q and not q["tlx"].get("skipped"):
        tlx_scores(q["tlx"]["ratings"], q["tlx"].get("choices"))
    if "handling" in q and not q["handling"].get("skipped"):
        r = q["handling"]["rating"]
        if r not in range(1, 11):
            raise ValueError(f"handling rating must be 1-10, got {r!r}")
    return q
