"""Autopilot course keeping, linear part: evaluation function and the frequency-response
power loss (Hasegawa 1982, ch. 3 and 4.2).

PD autopilot delta* = -Kp (1 + TD s) (psi + psi_N) (Appendix IV), steering gear
1/(1 + TE s), ship K (1 + T3 s)/((1 + T1 s)(1 + T2 s)) from rudder to rate, compass 1/s.
With the yaw-rate disturbance s psi_N (4.19) as input and the characteristic
polynomial Q(s) = s (1 + TE s)(1 + T1 s)(1 + T2 s) + Kp K (1 + TD s)(1 + T3 s):

    (psi + psi_N) / (s psi_N)   = (1 + TE s)(1 + T1 s)(1 + T2 s) / Q(s)          (4.3)
    (s psi + s psi_N) / (s psi_N) = s (1 + TE s)(1 + T1 s)(1 + T2 s) / Q(s)       (4.4)
    delta / (s psi_N)           = -Kp (1 + TD s)(1 + T1 s)(1 + T2 s) / Q(s)       (4.6)

and each output spectrum is |H|^2 S_i (4.7). The mean squares are the integrals of
those spectra; r'_M = r L/V leaves out the disturbance above ``wave_cutoff`` (0.4 rad/s,
the seed's choice: wave-induced yaw costs hardly any resistance). Then

    J (%) = l1 psi^2 + l2 delta^2 + l3 r'_M^2                                 (3.57), (3.80)

with l1 = 50 (constant speed) or 150 (on schedule) and l2, l3 from the hull (3.81).
An unstable (Kp, TD) gives J = inf and a stability margin saying by how much.

Everything is vectorised over a grid of (Kp, TD): the frequency axis is a set of
bins, each carrying the disturbance power inside it (energy-preserving), so that
mean squares are sums of |H|^2 x bin power.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources

import numpy as np

from shiphandling.sim.disturbance import DisturbanceSpectrum
from shiphandling.sim.ship import ShipParams

__all__ = ["Weights", "WeightsError", "load_weights", "hull_names", "weights_for_ship",
           "FrequencyGrid", "frequency_grid", "closed_loop", "mean_squares", "PowerLoss",
           "power_loss", "WAVE_CUTOFF"]

WAVE_CUTOFF = 0.4
"""rad/s: disturbance above this is wave-induced and left out of r'_M (ch. 4.2)."""


class WeightsError(ValueError):
    """Unknown hull or invalid weights."""


@dataclass(frozen=True)
class Weights:
    """l1 (psi^2), l2 (delta^2), l3 (r'^2) of (3.57); mean squares in rad^2."""

    l1: float
    l2: float
    l3: float
    hull: str = ""

    def __post_init__(self):
        for k in ("l1", "l2", "l3"):
            v = getattr(self, k)
            if not (isinstance(v, (int, float)) and np.isfinite(v) and v >= 0):
                raise WeightsError(f"weight {k} must be a finite number >= 0, got {v!r}")


def _hulls() -> dict:
    path = resources.files("shiphandling.analysis.autopilot") / "data" / "evaluation_weights.toml"
    return {h["name"]: h for h in tomllib.loads(path.read_text(encoding="utf-8"))["hull"]}


def hull_names() -> list[str]:
    return list(_hulls())


def load_weights(hull: str, schedule: bool = False) -> Weights:
    """Weights of a shipped hull; l1 = 150 on schedule, else 50 (3.82)-(3.83)."""
    hulls = _hulls()
    if hull not in hulls:
        raise WeightsError(f"unknown hull {hull!r}; known: {', '.join(hulls)}")
    h = hulls[hull]
    return Weights(150.0 if schedule else 50.0, float(h["l2"]), float(h["l3"]), hull)


def weights_for_ship(ship: ShipParams, hull: str | None = None, schedule: bool = False) -> Weights:
    """The hull given, or the E-series hull of an E-series ship (Table 4.2)."""
    if hull is None:
        prefix = ship.name.split("-")[0]
        if prefix not in _hulls() or not prefix.startswith("E"):
            raise WeightsError(f"ship {ship.name!r} is not an E-series ship: give a hull "
                               f"({', '.join(_hulls())})")
        hull = prefix
    return load_weights(hull, schedule)


@dataclass(frozen=True)
class FrequencyGrid:
    """Bin centres omega (rad/s) and the disturbance power per bin ((rad/s)^2), split
    into the part below the wave cutoff (``low``) and the whole (``total``)."""

    omega: np.ndarray
    total: np.ndarray
    low: np.ndarray
    wind: np.ndarray
    wave: np.ndarray


def frequency_grid(spectrum: DisturbanceSpectrum, n: int = 2000, w_min: float = 1e-3,
                   w_max: float | None = None, wave_cutoff: float = WAVE_CUTOFF,
                   include_wind: bool = True, include_waves: bool = True) -> FrequencyGrid:
    """Log-spaced bins over [w_min, w_max] with the disturbance power in each."""
    w_max = w_max or float(spectrum.omega[-1])
    edges = np.geomspace(w_min, w_max, n + 1)
    centre = np.sqrt(edges[:-1] * edges[1:])
    wind = spectrum.band_powers(edges, "wind") if include_wind else np.zeros(n)
    wave = spectrum.band_powers(edges, "wave") if include_waves else np.zeros(n)
    total = wind + wave
    # bins straddling the cutoff keep the share below it
    frac = np.clip((wave_cutoff - edges[:-1]) / (edges[1:] - edges[:-1]), 0.0, 1.0)
    return FrequencyGrid(centre, total, total * frac, wind, wave)


def _poly(Kp, TD, ship: ShipParams, s):
    """Numerator pieces and Q(s) on broadcast arrays (Kp, TD: (...,1); s: (n,))."""
    K, T1, T2, T3, TE = ship.K, ship.T1, ship.T2, ship.T3, ship.TE_eff
    plant_den = (1 + TE * s) * (1 + T1 * s) * (1 + T2 * s)
    Q = s * plant_den + Kp * K * (1 + TD * s) * (1 + T3 * s)
    return plant_den, Q


def closed_loop(Kp, TD, ship: ShipParams, omega):
    """H_psi (4.3), H_r (4.4) and H_delta (4.6) at j omega; Kp, TD broadcast against omega
    (give them a trailing axis of length 1)."""
    s = 1j * np.asarray(omega, float)
    Kp = np.asarray(Kp, float)
    TD = np.asarray(TD, float)
    plant_den, Q = _poly(Kp, TD, ship, s)
    H_psi = plant_den / Q
    H_r = s * plant_den / Q
    H_delta = -Kp * (1 + TD * s) * (1 + ship.T1 * s) * (1 + ship.T2 * s) / Q
    return H_psi, H_r, H_delta


def mean_squares(Kp, TD, ship: ShipParams, grid: FrequencyGrid):
    """Mean squares of psi + psi_N (rad^2), delta (rad^2) and r'_M (nondimensional^2)."""
    H_psi, H_r, H_delta = closed_loop(np.asarray(Kp)[..., None], np.asarray(TD)[..., None],
                                      ship, grid.omega)
    psi2 = np.sum(np.abs(H_psi) ** 2 * grid.total, axis=-1)
    delta2 = np.sum(np.abs(H_delta) ** 2 * grid.total, axis=-1)
    r2 = np.sum(np.abs(H_r) ** 2 * grid.low, axis=-1) * ship.L_over_V**2
    return psi2, delta2, r2


@dataclass(frozen=True)
class PowerLoss:
    """J (%) and its parts over a (Kp, TD) grid; inf where the loop is unstable."""

    Kp: np.ndarray
    TD: np.ndarray
    J: np.ndarray
    psi2: np.ndarray
    delta2: np.ndarray
    r2: np.ndarray
    stable: np.ndarray
    weights: Weights

    def to_dict(self) -> dict:
        def clean(a):
            return [None if not np.isfinite(v) else float(v) for v in np.ravel(a)]
        return {"Kp": clean(self.Kp), "TD_s": clean(self.TD), "J_percent": clean(self.J),
                "psi2_rad2": clean(self.psi2), "delta2_rad2": clean(self.delta2),
                "r2_nd": clean(self.r2), "stable": [bool(v) for v in np.ravel(self.stable)],
                "weights": {"l1": self.weights.l1, "l2": self.weights.l2, "l3": self.weights.l3,
                            "hull": self.weights.hull}}


def power_loss(Kp, TD, ship: ShipParams, grid: FrequencyGrid, weights: Weights,
               chunk: int = 1000) -> PowerLoss:
    """J (%) of (3.57) for every (Kp, TD) pair of broadcast arrays (vectorised over
    ``chunk`` points at a time to bound memory)."""
    from .stability import hurwitz_stable

    Kp, TD = np.broadcast_arrays(np.asarray(Kp, float), np.asarray(TD, float))
    flatK, flatT = Kp.ravel(), TD.ravel()
    out = [np.empty(flatK.size) for _ in range(3)]
    for a in range(0, flatK.size, chunk):
        b = min(a + chunk, flatK.size)
        for arr, val in zip(out, mean_squares(flatK[a:b], flatT[a:b], ship, grid)):
            arr[a:b] = val
    psi2, delta2, r2 = (o.reshape(Kp.shape) for o in out)
    stable = hurwitz_stable(Kp, TD, ship)
    J = weights.l1 * psi2 + weights.l2 * delta2 + weights.l3 * r2
    J = np.where(stable, J, np.inf)
    return PowerLoss(Kp, TD, J, np.where(stable, psi2, np.inf), np.where(stable, delta2, np.inf),
                     np.where(stable, r2, np.inf), stable, weights)
