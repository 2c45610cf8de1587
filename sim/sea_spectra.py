"""Disturbance spectra and the yaw-rate disturbance they induce (Hasegawa 1982,
ch. 4.3-4.4, Appendix III).

All spectra are one-sided in circular frequency omega (rad/s): the variance is
the integral of S(omega) d omega over omega > 0. Units are in the names:
``*_mps`` m/s, ``*_deg`` degrees, ``*_m`` metres, ``*_s`` seconds; angles passed
as ``*_rad`` are radians.

Angle conventions (the seed's Fig. 4.4):

- ``chi`` is the encounter angle between the ship's heading and the direction the
  waves travel: chi = 0 following sea, chi = 180 deg head sea;
- ``gamma_T`` is the true wind direction relative to the bow, measured so that
  gamma_T = 0 is a head wind (U_A = V + U_T); wind blows the way the waves go,
  so gamma_T = -(180 deg - chi) (the seed's pairs -150/30 deg and -60/120 deg).

Stand-ins for what the seed computed from hull data (documented choices):

- The equivalent-rudder coefficient f(gamma_A) of (4.13)-(4.14) came from
  Isherwood's wind coefficients and the hull's maneuvering derivatives. Here it is
  a parameter: a value in deg (Table 4.2 gives one per E-series ship and
  condition) or, by default, ``f_peak_deg * sin(gamma_A)`` (zero for head and
  stern winds, largest beam-on) with f_peak_deg = 0.3 deg, the order of the
  Table 4.2 values.
- The wave yaw RAO came from strip theory (out of scope). The default RAO is
  ``psi_a / zeta_a = C_psi * k * |sin chi| * exp(-0.5 (ln(lambda/L) / 0.7)^2)``
  (rad/m): heading amplitude proportional to wave slope k zeta_a, largest for
  beam components and for wavelengths near the ship length, with C_psi = 0.3.
  A tabulated RAO (omega in rad/s, amplitude in rad/m) can be supplied instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from .ship import ShipParams
from .units import DEG

__all__ = [
    "G",
    "SpectrumError",
    "issc_wave_spectrum",
    "davenport_gust_spectrum",
    "encounter_frequency",
    "encounter_spectrum",
    "apparent_wind",
    "wind_coefficients",
    "wind_force_moment",
    "equivalent_rudder_coefficient",
    "equivalent_rudder",
    "gust_rudder_spectrum",
    "ship_yaw_rate_gain_sq",
    "TabulatedRAO",
    "default_yaw_rao",
    "deposit_encountered",
]

G = 9.80665
"""Gravity (m/s^2)."""


class SpectrumError(ValueError):
    """A sea or wind parameter, or a frequency band, is out of range."""


def _positive(name: str, value: float, unit: str, allow_zero: bool = False) -> float:
    ok = math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
    if not ok:
        rule = ">= 0" if allow_zero else "> 0"
        raise SpectrumError(f"{name} must be finite and {rule} {unit}, got {value!r}")
    return float(value)


def issc_wave_spectrum(omega, H_m: float, T_s: float) -> np.ndarray:
    """ISSC (Pierson-Moskowitz type) wave-height spectrum (AIII.1), m^2 s.

    S_w(omega) = 0.11 H^2 omega_v^-1 (omega/omega_v)^-5 exp(-0.44 (omega/omega_v)^-4),
    omega_v = 2 pi / T_v. The extracted seed prints ``0.11 H_v`` without the
    square; with H^2 the variance is H^2/16, as a significant height requires.

    Parameters
    ----------
    omega : array_like
        Circular wave frequency (rad/s), >= 0.
    H_m : float
        Significant wave height (m), >= 0.
    T_s : float
        Mean wave period (s), > 0.
    """
    _positive("wave height", H_m, "m", allow_zero=True)
    _positive("wave period", T_s, "s")
    w = np.asarray(omega, dtype=float)
    wv = 2 * np.pi / T_s
    x = np.where(w > 0, w / wv, np.inf)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        s = 0.11 * H_m**2 / wv * x**-5 * np.exp(-0.44 * x**-4.0)
    return np.where(w > 0, np.nan_to_num(s, nan=0.0), 0.0)


def davenport_gust_spectrum(omega, U_mps: float, drag: float = 0.003) -> np.ndarray:
    """Davenport spectrum of the true-wind gust U~_T (AIII.3), (m/s)^2 s.

    S(omega) = 4 k U^2 / omega * x^2 / (1 + x^2)^(4/3), x = 600 omega / (pi U),
    i.e. (AIII.2) with n = omega / 2 pi. Its variance is 6 k U^2.

    Parameters
    ----------
    omega : array_like
        Circular frequency (rad/s).
    U_mps : float
        Mean true wind speed at 10 m (m/s), >= 0 (0 gives no gusts).
    drag : float
        Surface drag coefficient k (0.003 over water).
    """
    _positive("wind speed", U_mps, "m/s", allow_zero=True)
    _positive("surface drag coefficient", drag, "")
    w = np.asarray(omega, dtype=float)
    if U_mps == 0:
        return np.zeros_like(w)
    x = 600.0 * w / (np.pi * U_mps)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = 4.0 * drag * U_mps**2 / w * x**2 / (1.0 + x**2) ** (4.0 / 3.0)
    return np.where(w > 0, s, 0.0)


def encounter_frequency(omega, V_mps: float, chi_rad: float) -> np.ndarray:
    """Encounter frequency (4.9): omega_e = omega - omega^2 V cos(chi) / g (rad/s).

    Negative for fast following-sea components (the ship overtakes the waves).
    """
    w = np.asarray(omega, dtype=float)
    return w - w**2 * V_mps * np.cos(chi_rad) / G


def encounter_spectrum(omega_e, S_of_omega: Callable, V_mps: float, chi_rad: float) -> np.ndarray:
    """Spectrum seen on board at encounter frequencies ``omega_e`` (4.8).

    S_e(omega_e) = sum over the wave frequencies omega_i with |omega_e(omega_i)| =
    omega_e of S(omega_i) / |d omega_e / d omega|(omega_i), d omega_e/d omega =
    1 - 2 omega V cos(chi) / g.

    Following seas (cos chi > 0): the map folds at omega* = g / (2 V cos chi)
    where omega_e peaks at g / (4 V cos chi). Three branches then contribute:
    omega < omega*, omega > omega* with 0 < omega_e, and omega_e < 0 (counted at
    |omega_e|: the same line seen travelling the other way). The Jacobian is
    singular at the fold (an integrable singularity); this pointwise formula is
    infinite there. :func:`deposit_encountered` is the energy-preserving binned
    version used for time series.
    """
    we = np.asarray(omega_e, dtype=float)
    c = V_mps * np.cos(chi_rad) / G
    out = np.zeros_like(we)
    if abs(c) < 1e-15:
        return np.asarray(S_of_omega(we), dtype=float)
    # roots of c w^2 - w + we_signed = 0 for we_signed = +we and -we
    for sign in (+1.0, -1.0):
        disc = 1.0 - 4.0 * c * sign * we
        ok = disc >= 0
        sq = np.sqrt(np.where(ok, disc, 0.0))
        for root in ((1.0 - sq) / (2 * c), (1.0 + sq) / (2 * c)):
            valid = ok & (root > 0)
            if sign < 0:
                valid &= we > 0  # the negative branch counts only strictly folded lines
            jac = np.abs(1.0 - 2.0 * c * root)
            with np.errstate(divide="ignore", invalid="ignore"):
                contrib = np.where(valid, S_of_omega(np.where(valid, root, 1.0)) / jac, 0.0)
            out += np.nan_to_num(contrib, nan=0.0, posinf=np.inf)
    return out


def deposit_encountered(
    omega_fine: np.ndarray, density: np.ndarray, V_mps: float, chi_rad: float,
    omega_grid: np.ndarray,
) -> np.ndarray:
    """Energy-preserving encounter spectrum on a uniform ``omega_grid`` (rad/s).

    ``density`` is a spectral density on the uniform wave-frequency grid
    ``omega_fine``; each fine bin's power density*d omega is deposited into the
    two grid lines nearest its |omega_e| (cloud-in-cell weights), and the result is
    divided by the grid spacing.
    Handles the following-sea fold and its singular Jacobian without special cases.
    """
    dw_fine = omega_fine[1] - omega_fine[0]
    dw = omega_grid[1] - omega_grid[0]
    pos = (np.abs(encounter_frequency(omega_fine, V_mps, chi_rad)) - omega_grid[0]) / dw
    lower = np.floor(pos).astype(np.int64)
    frac = pos - lower
    power = density * dw_fine
    out = np.zeros(omega_grid.size)
    # cloud-in-cell: split each fine bin's power between the two nearest grid lines
    for idx, weight in ((lower, 1.0 - frac), (lower + 1, frac)):
        keep = (idx >= 0) & (idx < omega_grid.size)
        out += np.bincount(idx[keep], weights=(power * weight)[keep], minlength=omega_grid.size)
    return out / dw


def apparent_wind(V_mps: float, U_T_mps: float, gamma_T_rad: float) -> tuple[float, float]:
    """Apparent wind speed U_A (m/s) and direction gamma_A (rad) by (4.11).

    U_A = sqrt(V^2 + U_T^2 + 2 V U_T cos gamma_T);
    gamma_A = arccos((V^2 + U_A^2 - U_T^2) / (2 V U_A)), given the sign of gamma_T.
    """
    _positive("ship speed", V_mps, "m/s")
    _positive("true wind speed", U_T_mps, "m/s", allow_zero=True)
    U_A = math.sqrt(max(V_mps**2 + U_T_mps**2 + 2 * V_mps * U_T_mps * math.cos(gamma_T_rad), 0.0))
    if U_A == 0:
        return 0.0, 0.0
    c = (V_mps**2 + U_A**2 - U_T_mps**2) / (2 * V_mps * U_A)
    gamma_A = math.acos(max(-1.0, min(1.0, c)))
    return U_A, math.copysign(gamma_A, gamma_T_rad) if gamma_T_rad != 0 else gamma_A


def wind_coefficients(gamma_A_rad: float, C_Y_max: float = 0.9, C_N_max: float = 0.1
                      ) -> tuple[float, float]:
    """Stand-in wind coefficients for (4.12) where Isherwood's regression is not used:
    C_Y = C_Y_max sin(gamma_A) (largest beam-on) and C_N = C_N_max sin(2 gamma_A) (zero
    head-on, beam-on and astern). Magnitudes typical of merchant hulls; no seed basis."""
    return C_Y_max * math.sin(gamma_A_rad), C_N_max * math.sin(2 * gamma_A_rad)


def wind_force_moment(U_A_mps: float, C_Y: float, C_N: float, A_S_m2: float, L_m: float,
                      rho_air: float = 1.225) -> tuple[float, float]:
    """Lateral wind force Y_W (N) and yaw moment N_W (N m) by (4.12).

    Y_W = rho_a/2 A_S C_Y U_A^2,  N_W = rho_a/2 A_S L C_N U_A^2 (SI: rho_a in kg/m^3;
    the seed writes rho_a in kg s^2/m^4, i.e. gravitational units).
    """
    q = 0.5 * rho_air * U_A_mps**2 * A_S_m2
    return q * C_Y, q * L_m * C_N


def equivalent_rudder_coefficient(gamma_A_rad: float, f_deg: float | None = None,
                                  f_peak_deg: float = 0.3) -> float:
    """Equivalent-rudder coefficient f(gamma_A) of (4.13)-(4.14), in rad.

    ``f_deg`` given (e.g. from Table 4.2): that value. Otherwise the documented
    stand-in f_peak_deg * |sin gamma_A| (see the module docstring).
    """
    if f_deg is not None:
        return float(f_deg) * DEG
    return f_peak_deg * DEG * abs(math.sin(gamma_A_rad))


def equivalent_rudder(f_rad: float, U_A_mps: float, V_mps: float) -> float:
    """Steady equivalent rudder delta_W = f(gamma_A) (U_A / V)^2 (4.13), rad."""
    return f_rad * (U_A_mps / V_mps) ** 2


def gust_rudder_spectrum(omega, f_rad: float, U_T_mps: float, V_mps: float, gamma_T_rad: float,
                         drag: float = 0.003) -> np.ndarray:
    """Spectrum of the gust part of the equivalent rudder (4.16)-(4.18), rad^2 s.

    S_dW(omega) = {2 f (U_T + V cos gamma_T) / V^2}^2 S_UT(omega), with S_UT of (AIII.3).
    """
    gain = 2.0 * f_rad * (U_T_mps + V_mps * math.cos(gamma_T_rad)) / V_mps**2
    return gain**2 * davenport_gust_spectrum(omega, U_T_mps, drag)


def ship_yaw_rate_gain_sq(ship: ShipParams, omega) -> np.ndarray:
    """|s psi / delta|^2 of (4.5) at s = j omega: K^2 |1 + j w T3|^2 / (|1 + j w T1|^2 |1 + j w T2|^2)."""
    w = np.asarray(omega, dtype=float)
    return ship.K**2 * (1 + (w * ship.T3) ** 2) / ((1 + (w * ship.T1) ** 2) * (1 + (w * ship.T2) ** 2))


@dataclass(frozen=True)
class TabulatedRAO:
    """Heading RAO psi_a / zeta_a (rad/m) tabulated over wave frequency (rad/s),
    linearly interpolated, zero outside the table. Independent of chi unless the
    table was made for the condition."""

    omega: tuple[float, ...]
    amplitude: tuple[float, ...]

    def __post_init__(self):
        w = np.asarray(self.omega, float)
        a = np.asarray(self.amplitude, float)
        if w.ndim != 1 or w.size < 2 or w.size != a.size:
            raise SpectrumError("tabulated RAO needs >= 2 (omega, amplitude) pairs of equal length")
        if not (np.all(np.isfinite(w)) and np.all(np.isfinite(a))):
            raise SpectrumError("tabulated RAO has non-finite values")
        if np.any(np.diff(w) <= 0) or w[0] < 0 or np.any(a < 0):
            raise SpectrumError("tabulated RAO omega must increase from >= 0 and amplitudes be >= 0")

    def __call__(self, omega, L_m: float = 0.0, chi_rad: float = 0.0) -> np.ndarray:
        return np.interp(omega, self.omega, self.amplitude, left=0.0, right=0.0)


def default_yaw_rao(omega, L_m: float, chi_rad: float, C_psi: float = 0.3) -> np.ndarray:
    """Stand-in heading RAO psi_a / zeta_a (rad/m); see the module docstring."""
    w = np.asarray(omega, dtype=float)
    k = w**2 / G
    with np.errstate(divide="ignore"):
        lam_over_L = np.where(k > 0, 2 * np.pi / np.maximum(k, 1e-300) / L_m, np.inf)
        window = np.exp(-0.5 * (np.log(lam_over_L) / 0.7) ** 2)
    return C_psi * k * abs(math.sin(chi_rad)) * np.where(np.isfinite(window), window, 0.0)
