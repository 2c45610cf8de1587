"""Where the autopilot findings hold: the optimum phase margin and the minimum power
loss of ch. 4 (E-series, PD autopilot) against the stand-ins this project had to choose.

The seed finds the minimum J at a phase margin of 10-30 deg with J about 1 % (ch. 4.5,
Figs. 4.23-4.33). Two inputs of that result came from data the seed does not print and
are stand-ins here (sim.sea_spectra): the gain C_psi of the wave yaw RAO and the
equivalent-rudder coefficient f(gamma_A) of (4.13) (Table 4.2 where tabulated). Each
row is the (Kp, TD) map minimum (analysis.autopilot.studies.power_loss_map) of one ship
in one sea with one pair of stand-in values; ``holds`` says whether the seed's finding
holds there: optimum phase margin within 10-30 deg and minimum J within 0.5-2 %.
"""

from __future__ import annotations

from dataclasses import replace

import pandas as pd

from shiphandling.sim.sea import SeaState
from shiphandling.sim.ship import ShipParams

from .studies import AutopilotCondition, power_loss_map

__all__ = ["SEED_MARGIN_DEG", "SEED_J_PERCENT", "sensitivity_rows", "calibration_table"]

SEED_MARGIN_DEG = (10.0, 30.0)
SEED_J_PERCENT = (0.5, 2.0)


def sensitivity_rows(ships: list[ShipParams], seas: list[SeaState], C_psi_values, f_values,
                     kp_max: float = 4.0, td_max: float = 80.0, n: int = 60,
                     n_omega: int = 1000) -> pd.DataFrame:
    """One row per ship x sea x C_psi x f (f None = the ship's own Table 4.2 value)."""
    rows = []
    for ship in ships:
        for sea in seas:
            for C in C_psi_values:
                for f in f_values:
                    cond = AutopilotCondition.build(ship, replace(sea, C_psi=float(C), f_deg=f),
                                                    n_omega=n_omega)
                    lo = power_loss_map(cond, kp_max, td_max, n).minimum
                    pm, J = lo["phase_margin_deg"], lo["J_percent"]
                    rows.append({"ship": ship.name, "sea": sea.name, "C_psi": float(C),
                                 "f_deg": "Table 4.2" if f is None else float(f),
                                 "equivalent_rudder_f_deg": cond.spectrum.equivalent_rudder_f_deg,
                                 "J_min_percent": J, "Kp": lo["Kp"], "TD_s": lo["TD_s"],
                                 "phase_margin_deg": pm,
                                 "margin_holds": SEED_MARGIN_DEG[0] <= pm <= SEED_MARGIN_DEG[1],
                                 "J_holds": SEED_J_PERCENT[0] <= J <= SEED_J_PERCENT[1]})
    out = pd.DataFrame(rows)
    out["holds"] = out["margin_holds"] & out["J_holds"]
    return out


def calibration_table(rows: pd.DataFrame) -> pd.DataFrame:
    """Per (sea, C_psi, f): in how many ships the finding holds, and the ranges."""
    g = rows.groupby(["sea", "C_psi", "f_deg"], sort=False)
    return pd.DataFrame({
        "ships": g.size(), "holds": g["holds"].sum(), "margin_holds": g["margin_holds"].sum(),
        "J_holds": g["J_holds"].sum(),
        "phase_margin_min_deg": g["phase_margin_deg"].min(),
        "phase_margin_max_deg": g["phase_margin_deg"].max(),
        "J_min_lo_percent": g["J_min_percent"].min(), "J_min_hi_percent": g["J_min_percent"].max(),
    }).reset_index()
