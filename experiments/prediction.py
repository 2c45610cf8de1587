"""Predicted trials of participant models on the batched core (docs/prediction.md).

A participant's model (analysis.helmsman.participant_model) is carried to a ship and sea
by the same adaptation as the human-limited virtual helmsmen (sim.human_operators.adapt):
each of ``draws`` operators drawn from the model's uncertainty (parameters and the
between-trial spread) adapts to the ship and steers one virtual trial with its own sea
realisation and remnant seed (experiments.limits.runner.run_cells, scores only).

Per prediction, median and 95 % interval over the draws: the crossover, the phase margin
and the lead the adapted operator puts at it (its describing function with the gear and
ship model: what a perfect measurement of that trial would read; the margin's and the
lead's intervals widened in quadrature by the model's own error, MODEL_ERROR_SD_DEG), the rms heading error
after the run-in and the probability of losing control (the share of draws lost, with a
Wilson interval). Flags say where the prediction leaves what the person showed, or cannot be sharp:
``lead_beyond_shown`` (the lead the ship asks for exceeds the largest the person showed,
and their limit was never reached, so the prediction rests on the model's box for it),
``margin_not_shown`` (no trial showed the person below their lead limit, so the margin
they aim at is the box's, and this ship would be steered below the limit),
``need_extrapolated`` (the ship needs more than 5 deg more, or less, lead than any ship
the model was fitted on) and ``outcome_uncertain`` (between 5 and 95 % of the draws lose
control: the rms heading error is a mixture of kept and lost trials, and its median
says little; measured on planted participants, such medians were up to 6 times off) and
``remnant_uncertain`` (the model's remnant corner lies in the operator's band, where the
residual also holds fit error: the rms may be too high), ``prediction_imprecise`` (the crossover's interval wider than +-20 % or the margin's or
lead's than +-5 deg, issue 36's target: the trials do not pin the model down).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import norm

from shiphandling.analysis.helmsman.loss_of_control import LossCriterion
from shiphandling.analysis.helmsman.flags import (IMPRECISE_HALF_WIDTH, NEED_EXTRAPOLATION_DEG,
                                                  PREDICTION_FLAGS, RMS_SPREAD_UNCERTAIN)
from shiphandling.analysis.helmsman.participant_model import MODEL_ERROR_SD_DEG, ParticipantModel
from shiphandling.sim.frequency import plant_phase, plant_response
from shiphandling.sim.human_operators import adapt
from shiphandling.sim.sea import SeaState
from shiphandling.sim.ship import ShipParams
from shiphandling.sim.units import DEG, wrap_deg

from .limits.runner import Cell
from .limits.study import chunk_cells, run_chunks

__all__ = ["Condition", "Prediction", "predict", "PREDICTION_FLAGS", "DEFAULT_DRAWS",
           "NEED_EXTRAPOLATION_DEG", "with_model_error"]

DEFAULT_DRAWS = 40
OUTCOME_UNCERTAIN = (0.05, 0.95)
MEASURES = ("crossover_rad_s", "phase_margin_deg", "helmsman_lead_deg", "rms_heading_deg")


@dataclass(frozen=True)
class Condition:
    """Where a model is predicted: ship, sea and the trial's timing."""

    ship: ShipParams
    sea: SeaState
    duration_s: float = 600.0
    run_in_s: float = 60.0
    dt: float = 0.05

    @property
    def label(self) -> str:
        return f"{self.ship.name} / {self.sea.name}"


@dataclass
class Prediction:
    """One participant on one condition: per measure (median, 2.5 %, 97.5 %) over the
    draws, the probability of losing control with its Wilson interval, and flags."""

    participant: str
    condition: Condition
    draws: int
    values: dict = field(default_factory=dict)
    p_lost: tuple = ()
    flags: list = field(default_factory=list)
    samples: dict = field(default_factory=dict, repr=False)

    def to_dict(self) -> dict:
        d = {"participant": self.participant, "ship": self.condition.ship.name,
             "sea": self.condition.sea.name, "duration_s": self.condition.duration_s,
             "draws": self.draws, "flags": list(self.flags),
             "p_lost": self.p_lost[0], "p_lost_ci": list(self.p_lost[1:])}
        for name, (mid, lo, hi) in self.values.items():
            d[name] = mid
            d[name.replace("_deg", "_ci_deg").replace("_rad_s", "_ci_rad_s")] = [lo, hi]
        return d


def wilson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a proportion k / n."""
    z = float(norm.ppf(0.5 + confidence / 2))
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, centre - half), min(1.0, centre + half))


def _loop_of(law, ship: ShipParams) -> tuple[float, float, float]:
    """(omega_c, margin deg, lead deg) of an adapted law with the gear and ship model."""
    w = law.omega_c
    L = complex(law.describing_function(w)) * complex(plant_response(ship, w))
    margin = float(wrap_deg(math.degrees(math.atan2(L.imag, L.real)) + 180.0))
    return w, margin, law.lead_rad / DEG


def with_model_error(name: str, q) -> tuple[float, float, float]:
    """(median, 2.5 %, 97.5 %) of a measure's draws; a margin's and a lead's interval
    widened on each side, in quadrature, by the model's own error
    (analysis.helmsman.participant_model.MODEL_ERROR_SD_DEG). The condition's mean over
    participants (experiments.participant_study.condition_mean) is widened by the same
    amount: the error is what the participants' trials share, so it does not average out
    over them either."""
    mid, lo, hi = (float(x) for x in q)
    if name in ("phase_margin_deg", "helmsman_lead_deg"):
        extra = float(norm.ppf(0.975)) * MODEL_ERROR_SD_DEG
        lo, hi = mid - math.hypot(mid - lo, extra), mid + math.hypot(hi - mid, extra)
    return mid, lo, hi


def _imprecise(values: dict) -> bool:
    for name, limit in IMPRECISE_HALF_WIDTH.items():
        mid, lo, hi = values[name]
        half = (hi - lo) / 2.0
        if half > (limit * mid if name == "crossover_rad_s" else limit):
            return True
    return False


def _flags(model: ParticipantModel, laws, ship: ShipParams, p_lost: float,
           values: dict) -> list[str]:
    flags = []
    needs = [t.need_deg for t in model.used]
    w = float(np.median([law.omega_c for law in laws]))
    need = -(float(plant_phase(ship, w)) + math.pi) / DEG
    wanted = need + model.margin_deg[1]
    if not model.lead_limit_observed and wanted > model.largest_lead_shown_deg:
        flags.append("lead_beyond_shown")
    if not model.margin_observed and wanted < model.lead_max_deg[1]:
        flags.append("margin_not_shown")
    if need > max(needs) + NEED_EXTRAPOLATION_DEG or need < min(needs) - NEED_EXTRAPOLATION_DEG:
        flags.append("need_extrapolated")
    _, rms_lo, rms_hi = values["rms_heading_deg"]
    if (OUTCOME_UNCERTAIN[0] < p_lost < OUTCOME_UNCERTAIN[1]
            or rms_hi > RMS_SPREAD_UNCERTAIN * rms_lo):
        flags.append("outcome_uncertain")
    if model.remnant_uncertain:
        flags.append("remnant_uncertain")
    if _imprecise(values):
        flags.append("prediction_imprecise")
    return flags


def predict(requests: list[tuple[ParticipantModel, Condition]], draws: int = DEFAULT_DRAWS,
            seed: int = 1, loss: LossCriterion = LossCriterion(), workers: int = 1,
            scheduler=None) -> list[Prediction]:
    """Predict every (model, condition) of ``requests`` (predictable models only); the
    virtual trials of all of them run together, one batch per trial timing, in chunks
    on ``workers`` local processes or a Dask ``scheduler`` as the limits study's are
    (experiments.limits.study.run_chunks)."""
    if draws < 2:
        raise ValueError(f"draws must be at least 2, got {draws}")
    cells, owner = [], []
    for r, (model, cond) in enumerate(requests):
        rng = np.random.default_rng([seed, r, 0x505245])
        for k, traits in enumerate(model.sample_traits(draws, rng)):
            cells.append(Cell(cond.ship, cond.sea, model.participant, r * draws + k + 1, traits,
                              cond.duration_s, cond.run_in_s, cond.dt, seed))
            owner.append(r)
    owner = np.array(owner)
    groups: dict[tuple, list[int]] = {}
    for j, c in enumerate(cells):
        groups.setdefault((c.dt, c.duration_s), []).append(j)
    rms = np.empty(len(cells))
    lost = np.zeros(len(cells), bool)
    for idx in groups.values():
        group = [cells[j] for j in idx]
        rows, _ = run_chunks(group, chunk_cells(group, workers), lambda i: (), loss, workers,
                             scheduler, None)
        rms[idx] = [rows[k]["rms_heading_deg"] for k in range(len(idx))]
        lost[idx] = [rows[k]["lost"] for k in range(len(idx))]
    laws = [adapt(c.traits, c.ship, c.dt) for c in cells]     # as the workers' helmsmen did
    out = []
    for r, (model, cond) in enumerate(requests):
        mine = np.flatnonzero(owner == r)
        loops = np.array([_loop_of(laws[j], cond.ship) for j in mine])
        samples = {"crossover_rad_s": loops[:, 0], "phase_margin_deg": loops[:, 1],
                   "helmsman_lead_deg": loops[:, 2], "rms_heading_deg": rms[mine]}
        values = {k: with_model_error(k, np.percentile(v, [50, 2.5, 97.5]))
                  for k, v in samples.items()}
        k_lost = int(lost[mine].sum())
        out.append(Prediction(model.participant, cond, draws, values,
                              (k_lost / draws, *wilson(k_lost, draws)),
                              _flags(model, [laws[j] for j in mine], cond.ship, k_lost / draws,
                                     values),
                              {**samples, "lost": lost[mine]}))
    return out
