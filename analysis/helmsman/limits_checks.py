"""The seed's claims about the allowable limits, checked on the limits study's tables.

Each check returns ``{"claim", "holds", "evidence", "figure"}``; ``holds`` is True, False
or None (not enough data to say). The claims (Hasegawa 1982):

1. performance worsens with the required lead within each L/V (ch. 2.4.1, Fig. 2.16);
2. loss of control rises steeply past about 30 deg of required lead (ch. 2.4.1,
   Figs. 2.17-2.18; ch. 2.6 (2));
3. the crossover sits near the ship's frequency of least lag (ch. 2.3.2, Figs. 2.10-2.15);
4. bang-bang steering orders the ships as linear steering does (ch. 2.4.1, last paragraph).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy.stats import spearmanr

__all__ = ["check_claims", "loss_by_sea_and_style", "lead_at_half_loss", "CROSSOVER_TOLERANCE",
           "UNTRUSTED_FLAGS"]

CROSSOVER_TOLERANCE = 0.30
"""Claim 3 holds when the median |identified / omega_theta_c - 1| is at most this."""
UNTRUSTED_FLAGS = {"trial_too_short", "crossover_below_band", "crossover_above_band",
                   "nonlinear", "interval_unbounded", "implausible_loop"}
"""An identified crossover carrying one of these flags is left out of claim 3 (the last
three: analyze withholds it, analysis.helmsman.trial)."""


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
            "holds": holds, "evidence": ev, "figure": "limits_scores.png"}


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
            "figure": "limits_crossover.png"}


def bangbang_same_ordering(ships: pd.DataFrame, other: str = "bangbang") -> dict:
    lin = ships[ships["style"] == "linear"].set_index(["ship", "sea"])
    bb = ships[ships["style"] == other].set_index(["ship", "sea"])
    common = lin.index.intersection(bb.index)
    if len(common) < 3:
        return {"claim": f"{other} steering orders the ships as linear steering does",
                "holds": None, "evidence": {"n_ships": len(common)}, "figure": "limits_scores.png"}
    rho_rms = _rho(lin.loc[common, "rms_heading_deg_median"], bb.loc[common, "rms_heading_deg_median"])
    rho_lead = _rho(bb.loc[common, "required_lead_deg"], bb.loc[common, "rms_heading_deg_median"])
    rho_lost = _rho(lin.loc[common, "lost_fraction"], bb.loc[common, "lost_fraction"])
    return {"claim": f"{other} steering orders the ships as linear steering does (Spearman rho "
                     "of the ships' median rms heading error, linear against "
                     f"{other}, >= 0.7)",
            "holds": bool(rho_rms >= 0.7), "figure": "limits_scores.png",
            "evidence": {"n_ships": len(common), "rho_rms_heading_linear_vs_other": rho_rms,
                         "rho_required_lead_vs_other_rms": rho_lead,
                         "rho_lost_fraction_linear_vs_other": rho_lost}}


def check_claims(trials: pd.DataFrame, ships: pd.DataFrame, identified: pd.DataFrame) -> list[dict]:
    """Every claim that the study's styles allow, in the order of the module docstring."""
    out = []
    if (ships["style"] == "linear").any():
        out += [worsens_with_lead(ships), loss_past_30(ships),
                crossover_near_least_lag(identified, trials)]
    for other in ("bangbang", "bangbang_deadzone"):
        if (ships["style"] == other).any() and (ships["style"] == "linear").any():
            out.append(bangbang_same_ordering(ships, other))
    return out
