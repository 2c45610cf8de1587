"""The seed's claims about the allowable limits, checked on the limits study's tables.

Each check returns ``{"claim", "holds", "evidence", "figure", "premise", "verdict"}``;
``holds`` is True, False or None (not enough data) at the study's own inputs. The claims
(Hasegawa 1982):

1. performance worsens with the required lead within each L/V (ch. 2.4.1, Fig. 2.16);
2. loss of control rises steeply past about 30 deg of required lead (ch. 2.4.1,
   Figs. 2.17-2.18; ch. 2.6 (2));
3. course keeping becomes hard past the 40-deg line of Fig. 2.19: ships needing more than
   40 deg of lead are lost, with rudder and yaw rising sharply (ch. 2.6 (1));
4. the crossover sits near the ship's frequency of least lag (ch. 2.3.2, Figs. 2.10-2.15);
5. the evaluation by the required lead holds for bang-bang steering too: the SR151
   helmsmen steered bang-bang and held course up to about 30 deg (ch. 2.4.1, last
   paragraph).

A claim's ``premise`` names the input of the virtual population it rests on. The
verdict (:func:`judge`) says what the simulation can show: ``by construction`` when the
claim is planted in the virtual helmsmen (claim 4: they are built to cross over at
crossover_scale x omega_theta_c), or when it holds at every value of its premise in the
sensitivity sweep (the lead limit at 20, 30 and 45 deg: a check that cannot fail when
its premise moves tests nothing); ``contradicts`` when the simulation shows the opposite
of the seed's finding (with the figures); else ``holds``, ``does not hold`` or ``not
enough data``.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy.stats import spearmanr

__all__ = ["check_claims", "loss_by_sea_and_style", "lead_at_half_loss", "CROSSOVER_TOLERANCE",
           "UNTRUSTED_FLAGS", "judge", "premise_checks", "LEAD_LIMIT_PREMISE", "VERDICTS",
           "SWEEP_FIGURES"]

LEAD_LIMIT_PREMISE = ("the population's lead limit: the mean of each virtual helmsman's "
                      "largest lead (sim.population, 30 deg)")
VERDICTS = ("holds", "does not hold", "not enough data", "by construction", "contradicts")
SWEEP_FIGURES = {"required_lead_at_half_loss_deg": "half lost at {:.1f} deg",
                 "lost_fraction_past_40_deg": "{:.0%} lost past 40 deg"}
"""How a sweep's key figure is printed, by its evidence key."""

CROSSOVER_TOLERANCE = 0.30
"""Claim 3 holds when the median |identified / omega_theta_c - 1| is at most this."""
UNTRUSTED_FLAGS = {"trial_too_short", "crossover_below_band", "crossover_above_band",
                   "nonlinear", "interval_unbounded", "loop_unidentified",
                   "implausible_loop"}
"""An identified crossover carrying one of these flags is left out of claim 3 (the last
four: analyze withholds it, analysis.helmsman.trial)."""


def _rho(x, y) -> float:
    if len(x) < 3 or np.ptp(np.asarray(x, float)) == 0 or np.ptp(np.asarray(y, float)) == 0:
        return float("nan")
    return float(spearmanr(x, y).statistic)


def worsens_with_lead(ships: pd.DataFrame, style: str = "linear") -> dict:
    rows = []
    for (sea, lv), g in ships[ships["style"] == style].groupby(["sea", "L_over_V_group_s"]):
        rows.append({"sea": sea, "L_over_V_group_s": float(lv), "n_ships": len(g),
                     "rho_rms_heading": _rho(g["required_lead_deg"], g["rms_heading_deg_median"]),
                     "rho_rms_rudder": _rho(g["required_lead_deg"], g["rms_rudder_deg_median"]),
                     "required_lead_range_deg": [float(g["required_lead_deg"].min()),
                                                 float(g["required_lead_deg"].max())],
                     "rms_heading_range_deg": [float(g["rms_heading_deg_median"].min()),
                                               float(g["rms_heading_deg_median"].max())]})
    rhos = [r["rho_rms_heading"] for r in rows if not math.isnan(r["rho_rms_heading"])]
    holds = None if not rhos else all(r > 0.5 for r in rhos)
    return {"claim": f"performance ({style} steering) worsens with the required lead within "
                     "each L/V (Spearman rho of median rms heading error > 0.5 in every row)",
            "holds": holds, "evidence": rows, "figure": "limits_scores.png"}


def lead_at_half_loss(ships: pd.DataFrame) -> float:
    """Required lead (deg) where the lost fraction first reaches 0.5, interpolated
    between ships ordered by required lead (NaN if it never does)."""
    g = ships.sort_values("required_lead_deg")
    x, y = g["required_lead_deg"].to_numpy(), g["lost_fraction"].to_numpy()
    # the running maximum keeps the first crossing of a noisy curve
    y = np.maximum.accumulate(y)
    above = np.flatnonzero(y >= 0.5)
    if not above.size:
        return float("nan")
    k = above[0]
    if k == 0:
        return float(x[0])
    return float(np.interp(0.5, [y[k - 1], y[k]], [x[k - 1], x[k]]))


def loss_by_sea_and_style(ships: pd.DataFrame) -> list[dict]:
    """Per sea and steering style: the share of trials lost and the required lead at
    which half are lost (:func:`lead_at_half_loss`, None if never). The one source of
    the figures ``study limits`` prints and writes to its JSON (they differed: the
    printed line took the first ship lost by half, 34.0 deg, the check interpolated,
    32.0 deg)."""
    out = []
    for sea in dict.fromkeys(ships["sea"]):
        for style in dict.fromkeys(ships["style"]):
            s = ships[(ships["sea"] == sea) & (ships["style"] == style)]
            if s.empty:
                continue
            half = lead_at_half_loss(s)
            out.append({"sea": sea, "style": style,
                        "lost_fraction": float(s["lost_fraction"].mean()),
                        "required_lead_at_half_loss_deg": None if math.isnan(half) else half})
    return out


def loss_past_30(ships: pd.DataFrame, style: str = "linear") -> dict:
    s = ships[ships["style"] == style]
    lead = s["required_lead_deg"]
    below, above = s[lead < 25], s[lead > 35]
    half = lead_at_half_loss(s)
    ev = {"lost_fraction_below_25_deg": float(below["lost_fraction"].mean()) if len(below) else None,
          "lost_fraction_25_35_deg": float(s[(lead >= 25) & (lead <= 35)]["lost_fraction"].mean())
          if ((lead >= 25) & (lead <= 35)).any() else None,
          "lost_fraction_above_35_deg": float(above["lost_fraction"].mean()) if len(above) else None,
          "required_lead_at_half_loss_deg": None if math.isnan(half) else half}
    if not len(below) or not len(above):
        holds = None
    else:
        holds = bool(ev["lost_fraction_below_25_deg"] <= 0.2 and ev["lost_fraction_above_35_deg"] >= 0.5
                     and not math.isnan(half) and 20 <= half <= 40)
    return {"claim": f"loss of control ({style} steering) rises steeply past about 30 deg of "
                     "required lead (lost fraction <= 0.2 below 25 deg, >= 0.5 above 35 deg, "
                     "half the trials lost at 20-40 deg)",
            "holds": holds, "evidence": ev, "figure": "limits_scores.png",
            "premise": LEAD_LIMIT_PREMISE, "key_figure": "required_lead_at_half_loss_deg"}


def lag_past_40(ships: pd.DataFrame, style: str = "linear") -> dict:
    """Claim 3: past the 40-deg line (required lead over 40 deg) course keeping is hard:
    at least 80 % of those ships' trials lost, and their median rms rudder and heading
    error at least twice those of the ships needing under 30 deg."""
    s = ships[ships["style"] == style]
    lead = s["required_lead_deg"]
    past, easy = s[lead > 40], s[lead < 30]

    def med(g, col):
        return float(g[col].median()) if len(g) else None

    ev = {"n_ships_past_40_deg": len(past), "n_ships_under_30_deg": len(easy),
          "lost_fraction_past_40_deg": float(past["lost_fraction"].mean()) if len(past) else None,
          "rms_rudder_deg_past_40": med(past, "rms_rudder_deg_median"),
          "rms_rudder_deg_under_30": med(easy, "rms_rudder_deg_median"),
          "rms_heading_deg_past_40": med(past, "rms_heading_deg_median"),
          "rms_heading_deg_under_30": med(easy, "rms_heading_deg_median")}
    if not len(past) or not len(easy):
        holds = None
    else:
        holds = bool(ev["lost_fraction_past_40_deg"] >= 0.8
                     and ev["rms_rudder_deg_past_40"] >= 2 * ev["rms_rudder_deg_under_30"]
                     and ev["rms_heading_deg_past_40"] >= 2 * ev["rms_heading_deg_under_30"])
    return {"claim": f"course keeping ({style} steering) is hard past the 40-deg line of Fig. "
                     "2.19 (ships needing over 40 deg of lead: >= 80 % lost, median rms rudder "
                     "and heading error >= 2 x those of ships needing under 30 deg)",
            "holds": holds, "evidence": ev, "figure": "limits_chart.png",
            "premise": LEAD_LIMIT_PREMISE, "key_figure": "lost_fraction_past_40_deg"}


def crossover_near_least_lag(identified: pd.DataFrame, trials: pd.DataFrame) -> dict:
    lost = trials[trials["style"] == "linear"].set_index(["ship", "sea", "participant"])["lost"]
    rows, ratios = [], []
    for r in identified.itertuples():
        flags = set(r.flags) if isinstance(r.flags, (list, tuple)) else set()
        wc = r.identified_crossover_radps
        was_lost = bool(lost.get((r.ship, r.sea, r.participant), False))
        usable = wc is not None and np.isfinite(wc) and not (flags & UNTRUSTED_FLAGS) and not was_lost
        ratio = float(wc / r.omega_theta_c_radps) if usable else None
        rows.append({"ship": r.ship, "sea": r.sea, "omega_theta_c_radps": r.omega_theta_c_radps,
                     "identified_crossover_radps": wc if usable else None, "ratio": ratio,
                     "left_out": None if usable else ("lost control" if was_lost else
                                                      ", ".join(sorted(flags & UNTRUSTED_FLAGS))
                                                      or "not identified")})
        if usable:
            ratios.append(ratio)
    med = float(np.median(np.abs(np.asarray(ratios) - 1))) if ratios else float("nan")
    holds = None if not ratios else bool(med <= CROSSOVER_TOLERANCE)
    return {"claim": "the identified crossover (2.6) sits near the ship's frequency of least lag "
                     f"(median |omega_c / omega_theta_c - 1| <= {CROSSOVER_TOLERANCE:g})",
            "holds": holds, "evidence": {"n_identified": len(ratios),
                                         "median_abs_deviation": None if math.isnan(med) else med,
                                         "trials": rows},
            "figure": "limits_crossover.png",
            "premise": "the virtual helmsmen's crossover placement: they are built to cross over "
                       "at crossover_scale x omega_theta_c (sim.human_operators); the check "
                       "tests the identification, not the seed's finding",
            "planted": True}


def bangbang_same_ordering(ships: pd.DataFrame, other: str = "bangbang") -> dict:
    """Claim 5, as the seed makes it: the SR151 helmsmen steered bang-bang and the
    evaluation by the required lead held for them, with course kept up to about 30 deg.
    ``contradicts`` when the simulated bang-bang helmsmen lose half their trials on a ship
    needing under 25 deg (with those ships, and what their loss follows instead)."""
    lin = ships[ships["style"] == "linear"].set_index(["ship", "sea"])
    bb = ships[ships["style"] == other].set_index(["ship", "sea"])
    common = lin.index.intersection(bb.index)
    claim = (f"{other} steering is judged by the required lead as linear steering is, with "
             "course kept up to about 30 deg (ch. 2.4.1: the SR151 helmsmen steered bang-bang); "
             "Spearman rho of the ships' median rms heading error, linear against "
             f"{other}, >= 0.7, and no ship needing under 25 deg lost by half")
    premise = (f"the {other} helmsman: rudder beyond half the loop width 2-8 deg and a dead "
               "zone of 0.5-2 deg (sim.population: assumptions, the seed gives no amplitudes)")
    if len(common) < 3:
        return {"claim": claim, "holds": None, "evidence": {"n_ships": len(common)},
                "figure": "limits_scores.png", "premise": premise}
    rho_rms = _rho(lin.loc[common, "rms_heading_deg_median"], bb.loc[common, "rms_heading_deg_median"])
    b = bb.loc[common].reset_index()
    early = b[(b["required_lead_deg"] < 25) & (b["lost_fraction"] >= 0.5)]
    half = lead_at_half_loss(b)
    ev = {"n_ships": len(common), "rho_rms_heading_linear_vs_other": rho_rms,
          "rho_required_lead_vs_other_rms": _rho(b["required_lead_deg"], b["rms_heading_deg_median"]),
          "rho_lost_fraction_linear_vs_other": _rho(lin.loc[common, "lost_fraction"],
                                                     bb.loc[common, "lost_fraction"]),
          "required_lead_at_half_loss_deg": None if math.isnan(half) else half,
          "ships_under_25_deg_lost_by_half": [
              {"ship": r.ship, "sea": r.sea, "required_lead_deg": float(r.required_lead_deg),
               "lost_fraction": float(r.lost_fraction), "L_over_V_s": float(r.L_over_V_s),
               "loop_width_deg": float(r.loop_width_deg)} for r in early.itertuples()],
          # what the bang-bang loss follows: the required lead, or the loop width and L/V
          "rho_lost_fraction_vs_required_lead": _rho(b["required_lead_deg"], b["lost_fraction"]),
          "rho_lost_fraction_vs_loop_width": _rho(b["loop_width_deg"], b["lost_fraction"]),
          "rho_lost_fraction_vs_L_over_V": _rho(b["L_over_V_s"], b["lost_fraction"])}
    ordered = bool(rho_rms >= 0.7) if not math.isnan(rho_rms) else None
    return {"claim": claim, "holds": None if ordered is None else bool(ordered and early.empty),
            "contradicts": not early.empty, "figure": "limits_scores.png", "evidence": ev,
            "premise": premise}


def _swept(check: dict, name: str, pairs) -> list[dict]:
    key = check.get("key_figure")
    return [{name: v, "holds": c["holds"], **({key: c["evidence"].get(key)} if key else {})}
            for v, c in pairs]


def judge(check: dict, sweep: list[tuple[float, dict]] = (),
          criterion: list[tuple[float, dict]] = ()) -> dict:
    """``check`` with its ``verdict`` (module docstring) and, for a claim resting on the
    lead limit, the ``sweep``: its result at each lead-limit mean (the study's own value
    included, as pairs (mean deg, check)). ``criterion`` pairs (lost_deg, check) give
    its result under other loss criteria, from the same trials (``loss_criterion_sweep``:
    how far the verdict depends on the definition of a loss; it does not set it)."""
    holds = check["holds"]
    out = dict(check)
    if sweep:
        out["sweep"] = _swept(check, "lead_limit_mean_deg", sweep)
    if criterion:
        out["loss_criterion_sweep"] = _swept(check, "lost_deg", criterion)
    if check.get("contradicts"):
        verdict = "contradicts"
    elif holds is None:
        verdict = "not enough data"
    elif holds and check.get("planted"):
        verdict = "by construction"
    elif holds and sweep and all(c["holds"] for _, c in sweep):
        verdict = "by construction"
    else:
        verdict = "holds" if holds else "does not hold"
    out["verdict"] = verdict
    out.pop("planted", None)
    out.pop("contradicts", None)
    out.pop("key_figure", None)
    out.setdefault("premise", None)
    return out


def premise_checks(ships: pd.DataFrame) -> list[dict]:
    """The checks that rest on the lead limit, in check_claims's order: what a
    sensitivity run recomputes (linear steering only)."""
    return [loss_past_30(ships), lag_past_40(ships)]


def _pairs(here: list[dict], value: float, others: dict[float, pd.DataFrame]) -> list[list]:
    """Per premise check, (value, check) pairs over ``value`` and the ``others`` tables."""
    there = {v: premise_checks(t) for v, t in others.items()}
    if not there:
        return [[] for _ in here]
    return [sorted([(value, c), *[(v, cs[i]) for v, cs in there.items()]], key=lambda p: p[0])
            for i, c in enumerate(here)]


def check_claims(trials: pd.DataFrame, ships: pd.DataFrame, identified: pd.DataFrame,
                 sweep: dict[float, pd.DataFrame] | None = None,
                 lead_limit_mean_deg: float = 30.0,
                 criterion: dict[float, pd.DataFrame] | None = None,
                 lost_deg: float = 15.0) -> list[dict]:
    """Every claim that the study's styles allow, in the order of the module docstring,
    judged (:func:`judge`); ``sweep`` maps other lead-limit means to the ship tables of
    linear steering run with them (the sensitivity runs), ``criterion`` other loss
    thresholds to the ship tables of the same trials judged by them."""
    out = []
    if (ships["style"] == "linear").any():
        here = premise_checks(ships)
        swept = _pairs(here, lead_limit_mean_deg, sweep or {})
        judged = _pairs(here, lost_deg, criterion or {})
        out += [judge(worsens_with_lead(ships)), judge(here[0], swept[0], judged[0]),
                judge(here[1], swept[1], judged[1]),
                judge(crossover_near_least_lag(identified, trials))]
    for other in ("bangbang", "bangbang_deadzone"):
        if (ships["style"] == other).any() and (ships["style"] == "linear").any():
            out.append(judge(bangbang_same_ordering(ships, other)))
    return out
