"""Closed-loop check of a trial's fitted operator (``replay TRIAL --model``).

The model check of the manual-control literature: the operator fitted to the trial
(the McRuer fit of analysis.helmsman.operator_fit with its remnant from the closed-loop
residual, analysis.helmsman.remnant_model) steers the trial's own recorded ship and
yaw-rate disturbance closed loop, once without remnant and with its remnant over
several seeds, and the runs are compared with the record:

- the variance accounted for (VAF, 1 - var(recorded - model) / var(recorded)) of the
  helm command and of the heading, without remnant (the fitted operator's own
  response to the disturbance) and with it (median over seeds);
- the scores the runs give (rms heading error, and the crossover, phase margin and
  lead their own analysis reads) against the trial's, each the median and range over
  the seeds.

A fit that describes the person reproduces the heading (VAF near 1 on a trial where
the disturbance dominates) and gives scores the recorded ones sit among; a VAF near 0
or negative, or measured scores outside the seeds' range, say that the fitted numbers
do not describe this trial's helmsman in closed loop.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from shiphandling.analysis.helmsman.operator_fit import MODELS
from shiphandling.analysis.helmsman.remnant_model import RemnantEstimate, remnant_estimate, vaf
from shiphandling.sim.controllers import McRuerHelmsman
from shiphandling.sim.units import DEG

from ...recorded import recorded_inputs
from .session import COLUMNS, CourseSession

__all__ = ["ModelCheck", "check_fitted_model", "DEFAULT_MODEL_SEEDS", "MODEL_SEED_TAG"]

DEFAULT_MODEL_SEEDS = 5
MODEL_SEED_TAG = 0x4D4F44
SCORES = ("rms_heading_deg", "crossover_rad_s", "phase_margin_deg", "helmsman_lead_deg")


@dataclass
class ModelCheck:
    """The check's figures (see the module docstring); ``measured`` and ``runs`` hold
    the four scores, ``runs`` one dict per seed."""

    log: Path
    fit: dict
    remnant: RemnantEstimate
    seeds: int
    vaf_helm: float
    vaf_heading: float
    vaf_helm_seeded: float
    vaf_heading_seeded: float
    measured: dict
    runs: list = field(default_factory=list)

    def summary(self, name: str) -> tuple[float, float, float]:
        """(median, min, max) of score ``name`` over the seeded runs (NaN where withheld)."""
        v = np.array([r[name] for r in self.runs], float)
        v = v[np.isfinite(v)]
        if v.size == 0:
            return (float("nan"),) * 3
        return float(np.median(v)), float(v.min()), float(v.max())

    def within(self, name: str) -> bool | None:
        """Whether the recorded score lies within the seeded runs' range (None when either
        is missing)."""
        mid, lo, hi = self.summary(name)
        m = self.measured.get(name)
        if m is None or not np.isfinite(m) or not np.isfinite(mid):
            return None
        return bool(lo <= m <= hi)

    def to_dict(self) -> dict:
        return {"log": str(self.log), "check": "closed-loop fitted operator",
                "fit": self.fit, "remnant": self.remnant.to_dict(), "seeds": self.seeds,
                "vaf_helm": self.vaf_helm, "vaf_heading": self.vaf_heading,
                "vaf_helm_with_remnant": self.vaf_helm_seeded,
                "vaf_heading_with_remnant": self.vaf_heading_seeded,
                "measured": self.measured,
                "predicted": {k: dict(zip(("median", "min", "max"), self.summary(k)))
                              for k in SCORES},
                "within_range": {k: self.within(k) for k in SCORES},
                "runs": self.runs}

    def lines(self) -> list[str]:
        p, absent = self.fit["params"], MODELS.get(self.fit["model"], {})
        bound = set(self.fit.get("at_bound") or ())

        def term(k):
            if k in absent:
                return f"no {k}"
            v = 0.0 if abs(p[k]) < 1e-9 else p[k]
            return f"{k} {v:.3g}{'' if k == 'Kp' else ' s'}{' (on a bound)' if k in bound else ''}"

        terms = ", ".join(term(k) for k in ("Kp", "TL", "TI", "tau", "TN"))
        out = [f"closed-loop check of the fitted operator of {self.log} (its recorded ship and "
               "disturbance; the fit steers)",
               f"  fit ({self.fit['model']}): {terms}; remnant {self.remnant.rms_rad / DEG:.2f} deg "
               f"rms, corner {self.remnant.omega_radps:.2f} rad/s",
               f"  VAF without remnant: helm {100 * self.vaf_helm:.1f} %, heading "
               f"{100 * self.vaf_heading:.1f} %; with remnant (median of {self.seeds} seeds): helm "
               f"{100 * self.vaf_helm_seeded:.1f} %, heading {100 * self.vaf_heading_seeded:.1f} %"]
        for name, label, unit, f in (("rms_heading_deg", "rms heading error", "deg", ".2f"),
                                     ("crossover_rad_s", "crossover", "rad/s", ".3f"),
                                     ("phase_margin_deg", "phase margin", "deg", ".1f"),
                                     ("helmsman_lead_deg", "helmsman lead", "deg", ".1f")):
            mid, lo, hi = self.summary(name)
            m = self.measured.get(name)
            ms = "withheld" if m is None or not np.isfinite(m) else f"{m:{f}}"
            ps = ("withheld in every run" if not np.isfinite(mid) else
                  f"{mid:{f}} (range {lo:{f}} to {hi:{f}})")
            verdict = {True: "within the runs' range", False: "OUTSIDE the runs' range",
                       None: ""}[self.within(name)]
            out.append(f"  {label}: recorded {ms} {unit}; model {ps} {unit} {verdict}".rstrip())
        return out


def _run(spec, fit, remnant: RemnantEstimate, dist, rng) -> pd.DataFrame:
    p = fit.simulated(spec.dt)
    helm = McRuerHelmsman(p["Kp"], p["TL"], p["TI"], p["tau"], p["TN"], dt=spec.dt,
                          remnant_rms=remnant.rms_rad if rng is not None else 0.0,
                          remnant_omega=remnant.omega_radps)
    helm.reset(rng)
    rows = []
    session = CourseSession(spec, None, helm, disturbance=dist)   # no folder: nothing to open
    session.listeners.append(rows.append)
    for _ in range(dist.size):
        session.step()
    return pd.DataFrame(rows, columns=list(COLUMNS))


def _after_run_in(frame: pd.DataFrame, run_in: float) -> pd.DataFrame:
    return frame[frame["t_s"] >= run_in - 1e-9]


def check_fitted_model(analysis, log, seeds: int = DEFAULT_MODEL_SEEDS) -> ModelCheck:
    """The closed-loop check of the trial ``log`` (experiments.trial_log.TrialLog) whose
    analysis is ``analysis`` (analysis.helmsman.trial.TrialAnalysis)."""
    from shiphandling.analysis.helmsman.trial import analyze_trial

    a, spec = analysis, analysis.spec
    if a.fit is None:
        why = next((n for n in a.notes if "McRuer fit" in n or "describing function" in n),
                   "no describing function to fit")
        raise ValueError(f"{log.folder}: no fitted operator to check ({why})")
    part = _after_run_in(a.frame, spec.run_in_s)
    rem = remnant_estimate(a.fit, part["heading_error_deg"].to_numpy() * DEG,
                           part["helm_cmd_rad"].to_numpy(), spec.dt)
    (dist,) = recorded_inputs(log, ("disturbance_radps",)).T
    rec_d, rec_psi = part["helm_cmd_rad"].to_numpy(), part["heading_rad"].to_numpy()

    def vafs(frame):
        f = _after_run_in(frame, spec.run_in_s)
        return vaf(rec_d, f["helm_cmd_rad"].to_numpy()), vaf(rec_psi, f["heading_rad"].to_numpy())

    v_helm, v_head = vafs(_run(spec, a.fit, rem, dist, None))
    runs, seeded = [], []
    for k in range(seeds):
        rng = np.random.default_rng([spec.seed, k, MODEL_SEED_TAG])
        frame = _run(spec, a.fit, rem, dist, rng)
        seeded.append(vafs(frame))
        b = analyze_trial(frame, spec, {}, key=f"model-seed-{k}", options=a.options, ship=a.ship)
        runs.append(_scores(b))
    seeded = np.array(seeded)
    return ModelCheck(Path(log.folder), a.fit.to_dict(), rem, seeds, v_helm, v_head,
                      float(np.median(seeded[:, 0])), float(np.median(seeded[:, 1])),
                      _scores(a), runs)


def _scores(a) -> dict:
    loop = a.loop
    nan = float("nan")
    return {"rms_heading_deg": a.scores.rms_heading_deg,
            "crossover_rad_s": loop.crossover_rad_s if loop else nan,
            "phase_margin_deg": loop.phase_margin_deg if loop else nan,
            "helmsman_lead_deg": loop.helmsman_lead_deg if loop else nan,
            "flags": list(a.flags)}
