"""The autopilot studies behind the ``autopilot`` commands, as functions that return
rows (the CLI only prints): J against TD (Figs. 4.23-4.33), the (Kp, TD) map with its
minimum and the weather adjust's 1 % oscillation-loss line (Fig. 5.32), and the
self-excited oscillation with J_0, J_N and J_NL (5.24)-(5.27)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shiphandling.sim.disturbance import DisturbanceSpectrum, yaw_disturbance_spectrum
from shiphandling.sim.sea import SeaState
from shiphandling.sim.ship import ShipParams

from .power_loss import (
    FrequencyGrid,
    PowerLoss,
    Weights,
    frequency_grid,
    load_weights,
    mean_squares,
    power_loss,
    weights_for_ship,
)
from .stability import MarginMap, hurwitz_margin, margin_map

__all__ = ["AutopilotCondition", "power_loss_rows", "PowerLossMap", "power_loss_map",
           "oscillation_rows", "one_percent_line"]


@dataclass(frozen=True)
class AutopilotCondition:
    """A ship in a sea state with its evaluation weights and frequency grid."""

    ship: ShipParams
    sea: SeaState
    weights: Weights
    spectrum: DisturbanceSpectrum
    grid: FrequencyGrid
    n_omega: int
    wind: bool

    @classmethod
    def build(cls, ship: ShipParams, sea: SeaState, hull: str | None = None,
              schedule: bool = False, n_omega: int = 2000, wind: bool = True):
        weights = load_weights(hull, schedule) if hull else weights_for_ship(ship, None, schedule)
        spectrum = yaw_disturbance_spectrum(ship, sea)
        grid = frequency_grid(spectrum, n=n_omega, include_wind=wind)
        return cls(ship, sea, weights, spectrum, grid, n_omega, wind)

    def waves_only(self) -> FrequencyGrid:
        return frequency_grid(self.spectrum, n=self.n_omega, include_wind=False)

    @property
    def title(self) -> str:
        return f"{self.ship.name} in '{self.sea.name}'"


def _or_none(v) -> float | None:
    return None if np.isnan(v) else float(v)


def power_loss_rows(cond: AutopilotCondition, kps, tds) -> tuple[list[dict], dict[float, PowerLoss]]:
    """J, mean squares, phase margin and Hurwitz margin for every (Kp, TD); and the
    power-loss curve per Kp (for the plot)."""
    tds = np.asarray(tds, float)
    curves = {kp: power_loss(kp, tds, cond.ship, cond.grid, cond.weights) for kp in kps}
    rows = []
    for kp, pl in curves.items():
        mm = margin_map(kp, tds, cond.ship)
        margin = hurwitz_margin(kp, tds, cond.ship)
        for i, td in enumerate(tds):
            stable = bool(pl.stable[i])
            rows.append({"Kp": kp, "TD_s": float(td), "stable": stable,
                         "J_percent": float(pl.J[i]) if stable else None,
                         "psi2_rad2": float(pl.psi2[i]) if stable else None,
                         "delta2_rad2": float(pl.delta2[i]) if stable else None,
                         "r2_nd": float(pl.r2[i]) if stable else None,
                         "phase_margin_deg": _or_none(mm.phase_margin_deg[i]),
                         "crossover_rad_s": _or_none(mm.crossover_rad_s[i]),
                         "hurwitz_margin": float(margin[i])})
    return rows, curves


def no_wind_curves(cond: AutopilotCondition, kps, tds) -> dict[float, PowerLoss]:
    """The same curves with the wind part switched off (Fig. 4.26's dashed lines)."""
    g = cond.waves_only()
    return {kp: power_loss(kp, np.asarray(tds, float), cond.ship, g, cond.weights) for kp in kps}


@dataclass(frozen=True)
class PowerLossMap:
    """J over a (Kp, TD) grid, its margins, the minimum and an optional line."""

    Kp: np.ndarray
    TD: np.ndarray
    power_loss: PowerLoss
    margins: MarginMap
    line: tuple[np.ndarray, np.ndarray] | None = None
    line_label: str = ""

    @property
    def minimum(self) -> dict:
        """Where J is least: J (%), Kp, TD (s) and the phase margin (deg) there."""
        i = np.unravel_index(np.argmin(self.power_loss.J), self.power_loss.J.shape)
        return {"J_percent": float(self.power_loss.J[i]), "Kp": float(self.Kp[i]),
                "TD_s": float(self.TD[i]),
                "phase_margin_deg": float(self.margins.phase_margin_deg[i])}


def power_loss_map(cond: AutopilotCondition, kp_max: float, td_max: float, n: int,
                   weather_adjust: str | None = None, width_deg: float = 1.0) -> PowerLossMap:
    """J over Kp in [0.05, kp_max] x TD in [0, td_max] (n x n), with the 1 %
    oscillation-loss line of a dead band or dual gain of half-width ``width_deg``."""
    Kp, TD = np.meshgrid(np.linspace(0.05, kp_max, n), np.linspace(0, td_max, n),
                         indexing="ij")
    pl = power_loss(Kp, TD, cond.ship, cond.grid, cond.weights)
    mm = margin_map(Kp, TD, cond.ship)
    if not weather_adjust:
        return PowerLossMap(Kp, TD, pl, mm)
    line = one_percent_line(cond, weather_adjust, math.radians(width_deg), Kp, TD, pl.stable)
    return PowerLossMap(Kp, TD, pl, mm, line,
                        f"{weather_adjust} a={width_deg:g} deg: oscillation loss 1 %")


def one_percent_line(cond: AutopilotCondition, kind: str, a: float, Kp, TD, stable):
    """Per Kp, the smallest TD above which the self-excited oscillation of a ``kind``
    weather adjust (half-width ``a`` rad) costs less than 1 % (Fig. 5.32)."""
    from .weather_adjust_loss import oscillation_grid, oscillation_loss

    if kind == "backlash":
        raise ValueError("the 1% oscillation-loss line is computed for deadband or dualgain")
    osc = oscillation_grid(kind, Kp, TD, cond.ship, a)
    J0 = oscillation_loss(osc["x0"], osc["omega0"], osc["N0"], Kp, TD, a, cond.ship, cond.weights)
    line = []
    for row in range(Kp.shape[0]):
        above = np.flatnonzero((J0[row] < 1.0) & stable[row])
        line.append(TD[row, above[0]] if above.size else np.nan)
    return Kp[:, 0], np.array(line)


def oscillation_rows(cond: AutopilotCondition, nonlinearity: str, width_deg: float,
                     low_gain: float, kps, tds) -> list[dict]:
    """Kochenburger's oscillation (5.1)-(5.2) and J_0, J_N, J_NL (5.24)-(5.27) for every
    (Kp, TD), with the linear J for comparison."""
    from .weather_adjust_loss import kochenburger, oscillation_loss, reduced_loss

    a = math.radians(width_deg)
    waves = cond.waves_only()
    w_wave = float((waves.omega * waves.total).sum() / max(waves.total.sum(), 1e-300))
    ship, weights = cond.ship, cond.weights
    rows = []
    for kp in kps:
        for td in tds:
            osc = kochenburger(nonlinearity, kp, td, ship, a, low_gain)
            J0 = float(oscillation_loss(osc.x0, osc.omega0, osc.N0, kp, td, a, ship, weights)) \
                if osc.exists else 0.0
            psi2, d2, r2 = (float(v) for v in mean_squares(kp, td, ship, cond.grid))
            d2w = float(mean_squares(kp, td, ship, waves)[1])
            JL = weights.l1 * psi2 + weights.l2 * d2 + weights.l3 * r2
            JN = float(reduced_loss(nonlinearity, a, psi2, d2, r2, d2w, w_wave, ship, weights,
                                    low_gain))
            rows.append({**osc.to_dict(), "J_linear_percent": JL, "J_0_percent": J0,
                         "J_N_percent": JN, "J_NL_percent": J0 + JN})
    return rows
