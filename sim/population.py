"""A population of virtual participants with human limits (sim.human_operators).

Each participant's traits are drawn from the distributions below, from
``numpy.random.default_rng([seed, number, POPULATION_TAG])``: participant ``P007`` of
seed 1 is the same person in a population of 5 or of 500, and in any order.

| trait | distribution | source |
| --- | --- | --- |
| lead_max (max net lead at crossover) | normal 30 deg, sd 10, within [10, 60] deg | Hasegawa (1982) ch. 2.3.2: "generally about 30 deg, about 60 deg at most" |
| margin aimed at | normal 30 deg, sd 8, within [10, 45] deg | Ferrell's 30-45 deg (seed ch. 2.4.1), widened down to what people accept |
| reaction delay tau | log-normal, median 0.33 s, sd(log) 0.2, within [0.2, 0.6] s | McRuer and Jex (1967), IEEE Trans. HFE-8: effective delay 0.2-0.5 s in compensatory tracking, more when lead is generated |
| neuromuscular lag TN | uniform 0.10-0.20 s | McRuer and Jex (1967): neuromuscular first-order lag about 0.1-0.2 s |
| crossover placement | log-normal factor on omega_theta_c, sd(log) 0.15, within [0.7, 1.4] | Figs. 2.10-2.15: "in most cases" at the frequency of least lag; the scatter is an assumption |
| remnant rms | log-normal, median 1 deg of rudder, sd(log) 0.4, within [0.3, 3] deg | assumption (the seed treats the remnant as secondary noise, Fig. 2.7) |
| bang-bang rudder beyond the half loop width | uniform 2-8 deg | assumption: SR151 helmsmen used bang-bang steering (ch. 2.4.1); no amplitudes are given |
| dead zone | uniform 0.5-2.0 deg | assumption: about the heading error a person reads off a compass card |

The medians are :class:`sim.human_operators.HumanTraits`'s defaults, so ``[virtual] kind =
"human"`` without further keys is the median person.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from .human_operators import STYLES, HumanTraits
from .units import DEG

__all__ = ["POPULATION_TAG", "Participant", "HumanPopulation", "draw_traits", "population",
           "participant_id", "LEAD_LIMIT_MEAN_DEG"]

POPULATION_TAG = 0x504F50
"""Third word of a virtual participant's trait seed, after the seed and their number."""


def participant_id(number: int) -> str:
    """``P001``, ``P002``, ...: the id of participant ``number`` (1-based)."""
    return f"P{number:03d}"


@dataclass(frozen=True)
class Participant:
    id: str
    number: int
    traits: HumanTraits


def _truncated_normal(rng, mean, sd, lo, hi) -> float:
    while True:                               # rejection: exact truncation, reproducible
        v = mean + sd * float(rng.standard_normal())
        if lo <= v <= hi:
            return v


def _truncated_lognormal(rng, median, sd_log, lo, hi) -> float:
    return math.exp(_truncated_normal(rng, math.log(median), sd_log, math.log(lo), math.log(hi)))


LEAD_LIMIT_MEAN_DEG = 30.0
"""Mean of the population's largest lead (the table above): "about 30 deg" (ch. 2.3.2)."""


def draw_traits(seed: int, number: int, style: str = "linear",
                lead_limit_mean_deg: float = LEAD_LIMIT_MEAN_DEG) -> HumanTraits:
    """The traits of participant ``number`` (>= 1) of population ``seed``; every trait is
    drawn in a fixed order whatever the style, so a person's linear and bang-bang
    selves share their lead, delay and lag. ``lead_limit_mean_deg`` moves the mean of
    the largest lead (the premise a sensitivity sweep of ``study limits`` varies; the
    truncation [10, 60] deg stays)."""
    if style not in STYLES:
        raise ValueError(f"style must be one of {list(STYLES)}, got {style!r}")
    if not (isinstance(number, int) and number >= 1):
        raise ValueError(f"participant number must be an integer >= 1, got {number!r}")
    rng = np.random.default_rng([int(seed), number, POPULATION_TAG])
    return HumanTraits(
        style=style,
        lead_max_rad=_truncated_normal(rng, float(lead_limit_mean_deg), 10.0, 10.0, 60.0) * DEG,
        margin_rad=_truncated_normal(rng, 30.0, 8.0, 10.0, 45.0) * DEG,
        tau_s=_truncated_lognormal(rng, 0.33, 0.2, 0.2, 0.6),
        TN_s=float(rng.uniform(0.10, 0.20)),
        crossover_scale=_truncated_lognormal(rng, 1.0, 0.15, 0.7, 1.4),
        remnant_rms_rad=_truncated_lognormal(rng, 1.0, 0.4, 0.3, 3.0) * DEG,
        extra_rudder_rad=float(rng.uniform(2.0, 8.0)) * DEG,
        deadzone_rad=float(rng.uniform(0.5, 2.0)) * DEG,
    )


def population(n: int, seed: int = 1, style: str = "linear",
               lead_limit_mean_deg: float = LEAD_LIMIT_MEAN_DEG) -> list[Participant]:
    """``n`` participants P001.. of population ``seed`` steering in ``style``."""
    if not (isinstance(n, int) and n >= 1):
        raise ValueError(f"population size must be an integer >= 1, got {n!r}")
    return [Participant(participant_id(k), k, draw_traits(seed, k, style, lead_limit_mean_deg))
            for k in range(1, n + 1)]


@dataclass(frozen=True)
class HumanPopulation:
    """A protocol's ``[virtual] kind = "human"`` with ``population_seed``: each
    participant steers with their own traits, drawn by their number from population
    ``seed`` (:func:`draw_traits`), with the protocol's explicit keys (``overrides``,
    typed field names) taking precedence."""

    kind = "human"
    seed: int
    style: str = "linear"
    overrides: tuple = ()

    def for_participant(self, number: int) -> HumanTraits:
        """The traits participant ``number`` (>= 1) steers with, saying where they came
        from (``drawn_as``)."""
        drawn = draw_traits(self.seed, number, self.style)
        return replace(drawn, **dict(self.overrides),
                       drawn_as=f"population {self.seed}, participant {number}")


def with_style(p: Participant, style: str) -> Participant:
    """The same person steering in another style."""
    return replace(p, traits=replace(p.traits, style=style))
