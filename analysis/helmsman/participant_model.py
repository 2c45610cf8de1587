"""A participant's operator model from their trials, as ch. 2.3.2 says a person adapts.

Per trial (:class:`TrialEvidence`, from a trial's analysis): the crossover omega_c, the
helmsman's net lead and the phase margin at it with their intervals (the local estimate
at the crossover, analysis.helmsman.local_loop), the lead the ship needs there, the
McRuer fit's effective lag and the remnant from the closed-loop residual
(analysis.helmsman.remnant_model).

Across trials (:func:`fit_participant`), the adaptation rule of the human-limited
helmsmen (sim.human_operators.adapt), with the person's own numbers:

- **crossover placement**: omega_c = s omega_theta_c (the frequency of least lag of ship
  and gear; "in most cases" there, Figs. 2.10-2.15). ln s is the inverse-variance mean
  of ln(omega_c / omega_theta_c) over trials; its spread for a new trial adds the
  between-trial variance (DerSimonian-Laird) to the mean's standard error.
- **lead**: lead = min(need + m, L_max), the lead the ship needs at the crossover plus
  the margin aimed at, up to the person's largest lead ("generally about 30 deg, about
  60 deg at most", ch. 2.3.2). (m, L_max) get a grid likelihood from the trials' leads
  and their standard errors (scaled up when the trials scatter more than their
  intervals say) over the box m in [0, 60] deg, L_max in [0, max(60, largest lead
  shown + 3 se)] deg (at most 85 deg, the virtual helmsmen's cap); draws come from it, so a limit no trial reached stays as wide as
  the box allows (``lead_limit_observed`` False) and a prediction that needs it says so.
- **own lag**: tau + TI + TN of each trial's McRuer fit (the fit trades TI against tau
  below 1 rad/s, their sum is what the band determines; on the default study's virtual
  participants the median is within 0.1 s of the planted tau + TN), the median over
  trials; simulated as TN = ``ASSUMED_TN_S`` and tau = the rest.
- **remnant**: the geometric mean of the remnant rms of the trials with a McRuer fit
  (own lag likewise; a trial whose loop is withheld still shows its remnant). A median
  corner below ``REMNANT_CORNER_MIN_RADPS`` marks it ``remnant_uncertain``. (spread as for the
  crossover), the median corner.

A participant is not predictable (``predictable`` False, with the reason) when any of
their trials is flagged ``nonlinear`` or ``time_varying`` (the describing function is
then an average or an equivalent gain, not an operator to carry to another ship), or
when fewer than two trials on different ships have their loop identified.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import norm

from shiphandling.sim.human_operators import MAX_NET_LEAD_DEG, HumanTraits
from shiphandling.sim.sea import SeaState
from shiphandling.sim.ship import ShipParams
from shiphandling.sim.units import DEG

from .remnant_model import RemnantEstimate, remnant_estimate

__all__ = ["TrialEvidence", "ParticipantModel", "fit_participant", "evidence_of",
           "without_ship", "UNPREDICTABLE_FLAGS", "ASSUMED_TN_S", "MARGIN_BOX_DEG", "LEAD_BOX_DEG",
           "MODEL_ERROR_SD_DEG"]

UNPREDICTABLE_FLAGS = ("nonlinear", "time_varying")
ASSUMED_TN_S = 0.15
"""s: the neuromuscular lag the simulated operator gets (McRuer and Jex 1967: 0.1-0.2 s);
only the total own lag is identified (module docstring)."""
MARGIN_BOX_DEG = (0.0, 60.0)
LEAD_BOX_DEG = (0.0, 60.0)
_GRID_STEP_DEG = 0.25
MODEL_ERROR_SD_DEG = 1.5
"""deg: the model's own error in a predicted margin and lead, added in quadrature to the
spread of the draws (experiments.prediction). Pooling a participant's trials averages
their scatter but not what they share: the local estimate's approximation (up to 0.9
deg without a remnant until the cubic was reported where it fits better, 0.35 since;
issue 32 item 3) and the remnant's pull through a weak
instrument (about -2 deg in the mean on the heavy sea, docs/analysis.md). Chosen on
docs/prediction.md's measurement among 0, 0.5, 1 and 1.5 deg, and checked on its
held-out population: the largest gave the unflagged margins and leads a coverage of
1.00 and no miss of the 5-deg target with ``prediction_imprecise`` at the target
itself (one miss, 5.3 deg, with the trial estimate since late 2026-12-24:
docs/prediction.md)."""
REMNANT_CORNER_MIN_RADPS = 1.0
"""rad/s: a remnant whose fitted corner lies below this sits in the operator's own band,
where the residual also holds what the McRuer fit misses (a narrow swell gave corners of
0.4-0.7 rad/s and rms 1.2-2.4 times the planted one): ``remnant_uncertain``."""


def _se(ci, confidence: float, log: bool = False) -> float:
    """Standard error from a symmetric-normal reading of an interval (None: NaN)."""
    if ci is None:
        return float("nan")
    lo, hi = (math.log(ci[0]), math.log(ci[1])) if log else ci
    return (hi - lo) / (2.0 * norm.ppf(0.5 + confidence / 2.0))


@dataclass(frozen=True)
class TrialEvidence:
    """What one trial says about its participant (angles in deg, frequencies rad/s);
    ``problem`` says why its loop cannot be used ("" when it can); ``own_lag_s`` (NaN) and
    ``remnant`` (None) are missing without a McRuer fit, which the loop does not need."""

    key: str
    participant: str
    ship: ShipParams
    sea: SeaState
    duration_s: float
    run_in_s: float
    dt: float
    omega_theta_c: float
    crossover: float
    crossover_se_log: float
    lead_deg: float
    lead_se_deg: float
    margin_deg: float
    margin_se_deg: float
    need_deg: float
    own_lag_s: float
    remnant: RemnantEstimate | None
    rms_heading_deg: float
    lost: bool
    flags: tuple[str, ...]
    problem: str = ""

    @property
    def usable(self) -> bool:
        return not self.problem

    def to_dict(self) -> dict:
        return {"key": self.key, "ship": self.ship.name, "sea": self.sea.name,
                "crossover_rad_s": self.crossover, "helmsman_lead_deg": self.lead_deg,
                "phase_margin_deg": self.margin_deg, "required_lead_deg": self.need_deg,
                "own_lag_s": self.own_lag_s,
                "remnant": self.remnant.to_dict() if self.remnant else None,
                "rms_heading_deg": self.rms_heading_deg, "lost_control": self.lost,
                "flags": list(self.flags), "problem": self.problem or None}


def evidence_of(a) -> TrialEvidence:
    """The evidence of one analysed course-keeping trial (analysis.helmsman.trial)."""
    spec, loop, conf = a.spec, a.loop, (a.options.confidence if a.options else 0.95)
    nan = float("nan")
    remnant, own_lag = None, nan
    if a.fit is not None:
        p = a.fit.params
        own_lag = p["tau"] + p["TI"] + a.fit.TN
        part = a.frame[a.frame["t_s"] >= spec.run_in_s - 1e-9]
        remnant = remnant_estimate(a.fit, part["heading_error_deg"].to_numpy() * DEG,
                                   part["helm_cmd_rad"].to_numpy(), spec.dt)
    if loop is None:
        problem = "its describing function was not estimated"
    elif a.withheld:
        problem = "its loop measures are withheld (" + next(iter(a.withheld.values())) + ")"
    elif not np.isfinite(loop.crossover_rad_s) or loop.helmsman_lead_ci_deg is None:
        problem = "its loop has no bounded crossover, margin and lead"
    else:
        problem = ""
    ok = loop is not None and not problem
    return TrialEvidence(
        a.key, spec.participant, a.ship, spec.sea, spec.duration_s, spec.run_in_s, spec.dt,
        a.omega_theta_c, loop.crossover_rad_s if ok else nan,
        _se(loop.crossover_ci_rad_s, conf, log=True) if ok else nan,
        loop.helmsman_lead_deg if ok else nan, _se(loop.helmsman_lead_ci_deg, conf) if ok else nan,
        loop.phase_margin_deg if ok else nan, _se(loop.phase_margin_ci_deg, conf) if ok else nan,
        loop.required_lead_at_crossover_deg if ok else nan, own_lag, remnant,
        a.scores.rms_heading_deg, bool(a.scores.lost_control), tuple(a.flags), problem)


def _pooled(x: np.ndarray, se: np.ndarray) -> tuple[float, float, float]:
    """Inverse-variance mean, its standard error and the between-trial sd
    (DerSimonian-Laird) of values ``x`` with standard errors ``se``."""
    se = np.where(np.isfinite(se) & (se > 0), se, np.nanmax(np.append(se[np.isfinite(se)], 1e-6)))
    w = 1.0 / se**2
    mean = float(np.sum(w * x) / np.sum(w))
    q = float(np.sum(w * (x - mean) ** 2))
    k = x.size
    c = float(np.sum(w) - np.sum(w**2) / np.sum(w))
    tau2 = max(0.0, (q - (k - 1)) / c) if k > 1 and c > 0 else 0.0
    w_re = 1.0 / (se**2 + tau2)
    mean_re = float(np.sum(w_re * x) / np.sum(w_re))
    return mean_re, float(math.sqrt(1.0 / np.sum(w_re))), math.sqrt(tau2)


@dataclass(frozen=True)
class LeadPosterior:
    """The grid likelihood of (m, L_max) given the trials' leads (module docstring)."""

    m_deg: np.ndarray
    lmax_deg: np.ndarray
    weight: np.ndarray          # normalised, over the flattened grid
    scale: float                # the factor the leads' standard errors were scaled by

    def draws(self, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        idx = rng.choice(self.weight.size, size=n, p=self.weight)
        i, j = np.unravel_index(idx, (self.m_deg.size, self.lmax_deg.size))
        jitter = rng.uniform(-0.5, 0.5, size=(2, n)) * _GRID_STEP_DEG
        m = np.clip(self.m_deg[i] + jitter[0], *MARGIN_BOX_DEG)
        lmax = np.clip(self.lmax_deg[j] + jitter[1], 0.0, self.lmax_deg[-1])
        return m, lmax

    def quantiles(self, which: str, q=(0.025, 0.5, 0.975)) -> list[float]:
        grid = self.m_deg if which == "m" else self.lmax_deg
        marg = self.weight.reshape(self.m_deg.size, self.lmax_deg.size).sum(axis=1 if which == "m" else 0)
        cdf = np.cumsum(marg)
        return [float(grid[min(np.searchsorted(cdf, x), grid.size - 1)]) for x in q]


def lead_posterior(need: np.ndarray, lead: np.ndarray, se: np.ndarray) -> LeadPosterior:
    """(m, L_max) on a grid: lead_i ~ N(min(need_i + m, L_max), se_i^2)."""
    top = min(max(LEAD_BOX_DEG[1], float(np.max(lead + 3 * se))), MAX_NET_LEAD_DEG)
    m = np.arange(MARGIN_BOX_DEG[0], MARGIN_BOX_DEG[1] + 1e-9, _GRID_STEP_DEG)
    lmax = np.arange(LEAD_BOX_DEG[0], top + 1e-9, _GRID_STEP_DEG)
    pred = np.minimum(need[:, None, None] + m[None, :, None], lmax[None, None, :])
    chi2 = np.sum(((lead[:, None, None] - pred) / se[:, None, None]) ** 2, axis=0)
    dof = lead.size - 2
    scale = math.sqrt(max(1.0, float(chi2.min()) / dof)) if dof > 0 else 1.0
    logw = -0.5 * (chi2 - chi2.min()) / scale**2
    w = np.exp(logw).ravel()
    return LeadPosterior(m, lmax, w / w.sum(), scale)


@dataclass(frozen=True)
class ParticipantModel:
    """One participant's fitted operator and adaptation (module docstring); angles deg.
    ``predictable`` False carries the reason and no estimates."""

    participant: str
    trials: tuple[TrialEvidence, ...]
    predictable: bool
    reason: str = ""
    crossover_scale: float = float("nan")
    crossover_scale_se_log: float = float("nan")
    crossover_scale_between_log: float = float("nan")
    margin_deg: tuple = ()            # (2.5 %, median, 97.5 %)
    lead_max_deg: tuple = ()
    lead_limit_observed: bool = False
    margin_observed: bool = False
    largest_lead_shown_deg: float = float("nan")
    own_lag_s: float = float("nan")
    remnant_rms_deg: float = float("nan")
    remnant_rms_sd_log: float = float("nan")
    remnant_omega_radps: float = float("nan")
    lead_scale: float = 1.0
    remnant_uncertain: bool = False
    posterior: LeadPosterior | None = field(default=None, repr=False, compare=False)

    @property
    def used(self) -> list[TrialEvidence]:
        return [t for t in self.trials if t.usable]

    def traits(self) -> HumanTraits:
        """The point model as the simulator's human-limited helmsman."""
        return self._traits(self.crossover_scale, self.margin_deg[1], self.lead_max_deg[1],
                            self.remnant_rms_deg)

    def _traits(self, scale, m_deg, lmax_deg, remnant_deg) -> HumanTraits:
        return HumanTraits(style="linear", lead_max_rad=float(lmax_deg) * DEG,
                           margin_rad=float(m_deg) * DEG,
                           tau_s=max(self.own_lag_s - ASSUMED_TN_S, 0.0), TN_s=ASSUMED_TN_S,
                           crossover_scale=float(scale), remnant_rms_rad=float(remnant_deg) * DEG,
                           remnant_omega_radps=float(self.remnant_omega_radps),
                           drawn_as=f"model of {self.participant}")

    def sample_traits(self, n: int, rng: np.random.Generator) -> list[HumanTraits]:
        """``n`` operators a new trial of this person could bring: parameter uncertainty
        and between-trial spread (module docstring)."""
        if not self.predictable:
            raise ValueError(f"{self.participant} is not predictable: {self.reason}")
        sd = math.hypot(self.crossover_scale_se_log, self.crossover_scale_between_log)
        scale = np.exp(math.log(self.crossover_scale) + sd * rng.standard_normal(n))
        m, lmax = self.posterior.draws(n, rng)
        rem = np.exp(math.log(self.remnant_rms_deg) + self.remnant_rms_sd_log * rng.standard_normal(n))
        return [self._traits(scale[k], m[k], lmax[k], rem[k]) for k in range(n)]

    def to_dict(self) -> dict:
        d = {"participant": self.participant, "predictable": self.predictable,
             "reason": self.reason or None, "trials": [t.to_dict() for t in self.trials]}
        if self.predictable:
            d.update(crossover_scale=self.crossover_scale,
                     crossover_scale_se_log=self.crossover_scale_se_log,
                     crossover_scale_between_trials_sd_log=self.crossover_scale_between_log,
                     margin_aimed_deg=self.margin_deg[1], margin_aimed_ci_deg=[self.margin_deg[0], self.margin_deg[2]],
                     lead_max_deg=self.lead_max_deg[1], lead_max_ci_deg=[self.lead_max_deg[0], self.lead_max_deg[2]],
                     lead_limit_observed=self.lead_limit_observed,
                     margin_observed=self.margin_observed,
                     largest_lead_shown_deg=self.largest_lead_shown_deg,
                     own_lag_s=self.own_lag_s, simulated_TN_s=ASSUMED_TN_S,
                     remnant_rms_deg=self.remnant_rms_deg,
                     remnant_rms_sd_log=self.remnant_rms_sd_log,
                     remnant_omega_radps=self.remnant_omega_radps,
                     remnant_uncertain=self.remnant_uncertain,
                     lead_se_scale=self.lead_scale)
        return d


def _not_predictable(participant, trials, reason) -> ParticipantModel:
    return ParticipantModel(participant, tuple(trials), False, reason)


def fit_participant(trials: list[TrialEvidence], participant: str | None = None) -> ParticipantModel:
    """The model of one participant from their (main) trials' evidence."""
    trials = list(trials)
    who = participant or (trials[0].participant if trials else "?")
    flagged = [(t.key, f) for t in trials for f in t.flags if f in UNPREDICTABLE_FLAGS]
    if flagged:
        kinds = sorted({f for _, f in flagged})
        return _not_predictable(who, trials, f"flagged {' and '.join(kinds)} in "
                                f"{len({k for k, _ in flagged})} of {len(trials)} trials "
                                f"({', '.join(sorted({k for k, _ in flagged}))}): the describing "
                                "function is not an operator to carry to another ship")
    used = [t for t in trials if t.usable]
    if len({t.ship.name for t in used}) < 2:
        why = "; ".join(f"{t.key}: {t.problem}" for t in trials if t.problem)
        return _not_predictable(who, trials, f"{len(used)} of {len(trials)} trials have their "
                                "loop identified, on fewer than two ships (a model needs two)"
                                + (f" ({why})" if why else ""))
    x = np.log([t.crossover / t.omega_theta_c for t in used])
    s_mean, s_se, s_between = _pooled(x, np.array([t.crossover_se_log for t in used]))
    need = np.array([t.need_deg for t in used])
    lead = np.array([t.lead_deg for t in used])
    se = np.array([t.lead_se_deg for t in used])
    se = np.where(np.isfinite(se) & (se > 0), se, 1.0)
    post = lead_posterior(need, lead, se)
    m_q, l_q = post.quantiles("m"), post.quantiles("lmax")
    rng = np.random.default_rng(0)
    m_d, l_d = post.draws(4000, rng)
    constrained = np.any(need[None, :] + m_d[:, None] > l_d[:, None], axis=1)
    free = np.any(need[None, :] + m_d[:, None] < l_d[:, None], axis=1)
    rem = [t.remnant for t in trials if t.remnant is not None and math.isfinite(t.remnant.omega_radps)
           and t.remnant.rms_rad > 0]
    if not rem:
        return _not_predictable(who, trials, "no trial has a McRuer fit, so the own lag and "
                                "the remnant are unknown")
    r_log = np.log([r.rms_rad / DEG for r in rem])
    lags = [t.own_lag_s for t in trials if math.isfinite(t.own_lag_s)]
    return ParticipantModel(
        who, tuple(trials), True, "", math.exp(s_mean), s_se, s_between, tuple(m_q), tuple(l_q),
        bool(np.mean(constrained) > 0.5), bool(np.mean(free) > 0.5), float(lead.max()),
        float(np.median(lags)), float(math.exp(r_log.mean())),
        float(r_log.std(ddof=1)) if r_log.size > 1 else 0.0,
        float(np.median([r.omega_radps for r in rem])), post.scale,
        bool(np.median([r.omega_radps for r in rem]) < REMNANT_CORNER_MIN_RADPS), post)


def without_ship(model_trials: list[TrialEvidence], ship: str) -> list[TrialEvidence]:
    """The trials of a participant on every ship but ``ship`` (leave-one-ship-out)."""
    return [t for t in model_trials if t.ship.name != ship]
