"""Named sea states (``sim/data/sea_states.toml``) and how a trial refers to one.

A sea state is referred to by name (``"standard"``) or by a TOML file path holding
one ``[[sea]]`` table (``PATH#NAME`` for a file with several), in the schema
documented at the top of the shipped file. Degrees live only in the file; the
:class:`SeaState` holds radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path

from .catalog_files import read_toml, resolve, tables_of
from .ship import DEG
from .spectra import SpectrumError

__all__ = ["SeaState", "SeaStateError", "load_sea", "sea_names", "table_4_2_f_deg", "SEA_FILE"]

SEA_FILE = Path(__file__).with_name("data") / "sea_states.toml"


class SeaStateError(SpectrumError):
    """A sea state is unknown, incomplete or out of range."""


@dataclass(frozen=True)
class SeaState:
    """Wind and waves of one condition. Angles in rad, speeds in m/s.

    Parameters
    ----------
    name : str
    wind_mps : float
        Mean true wind speed U_T at 10 m (m/s), >= 0.
    gamma_T : float
        True wind direction relative to the bow (rad); 0 = head wind (4.11).
    wave_height_m : float
        Significant wave height H_1/3 (m), >= 0.
    wave_period_s : float
        Mean wave period T_v (s), > 0 (ignored when the height is 0).
    chi : float
        Encounter angle with the waves (rad); 0 = following sea (4.9).
    drag : float
        Surface drag coefficient k of (AIII.3), default 0.003 over water.
    f_deg : float or None
        Equivalent-rudder coefficient f(gamma_A) (deg) to use for every ship;
        None = Table 4.2 for E-series ships, else the stand-in of sim.spectra.
    C_psi : float
        Gain of the stand-in wave yaw RAO (sim.spectra.default_yaw_rao).
    rao_file : str
        Optional CSV with columns omega_radps, psi_per_zeta_radpm (tabulated RAO).
    description : str
    """

    name: str
    wind_mps: float
    gamma_T: float
    wave_height_m: float
    wave_period_s: float
    chi: float
    drag: float = 0.003
    f_deg: float | None = None
    C_psi: float = 0.3
    rao_file: str = ""
    description: str = ""

    def __post_init__(self):
        def bad(field, rule):
            raise SeaStateError(
                f"sea state {self.name!r}: {field} {rule}, got {getattr(self, field)!r}")

        for f in ("wind_mps", "gamma_T", "wave_height_m", "wave_period_s", "chi", "drag", "C_psi"):
            v = getattr(self, f)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                bad(f, "must be a finite number")
        if self.wind_mps < 0:
            bad("wind_mps", "must be >= 0 m/s")
        if self.wave_height_m < 0:
            bad("wave_height_m", "must be >= 0 m")
        if self.wave_period_s <= 0:
            bad("wave_period_s", "must be > 0 s")
        if self.drag <= 0:
            bad("drag", "must be > 0")
        if self.C_psi < 0:
            bad("C_psi", "must be >= 0")
        if self.f_deg is not None and not math.isfinite(self.f_deg):
            bad("f_deg", "must be finite")

    @property
    def calm(self) -> bool:
        """No wind and no waves."""
        return self.wind_mps == 0 and self.wave_height_m == 0

    def to_dict(self) -> dict:
        """Fields in the file's units (deg), for sidecars and reports."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d["gamma_T_deg"] = d.pop("gamma_T") / DEG
        d["encounter_deg"] = d.pop("chi") / DEG
        return d


_KEYS = {"name", "description", "wind_mps", "wind_dir_deg", "wave_height_m", "wave_period_s",
         "encounter_deg", "drag", "f_deg", "C_psi", "rao_file"}


def sea_from_table(t: dict, origin: str = "sea table") -> SeaState:
    """One ``[[sea]]`` TOML table to a SeaState; errors name the file, sea and key."""
    name = t.get("name")
    where = f"{origin}: sea state {name!r}"
    if not isinstance(name, str) or not name:
        raise SeaStateError(f"{origin}: a [[sea]] table is missing 'name'")
    unknown = set(t) - _KEYS
    if unknown:
        raise SeaStateError(f"{where}: unknown key(s) {sorted(unknown)}; known: {sorted(_KEYS)}")
    missing = {"wind_mps", "wave_height_m", "encounter_deg"} - set(t)
    if missing:
        raise SeaStateError(f"{where}: missing key(s) {sorted(missing)}")
    for k, v in t.items():
        if k in ("name", "description", "rao_file"):
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise SeaStateError(f"{where}: {k} must be a number, got {v!r}")
    chi = float(t["encounter_deg"]) * DEG
    gamma_T = float(t.get("wind_dir_deg", -(180.0 - t["encounter_deg"]))) * DEG
    H = float(t["wave_height_m"])
    if H > 0 and "wave_period_s" not in t:
        raise SeaStateError(f"{where}: wave_period_s is required when wave_height_m > 0")
    try:
        return SeaState(
            name=name, wind_mps=float(t["wind_mps"]), gamma_T=gamma_T, wave_height_m=H,
            wave_period_s=float(t.get("wave_period_s", 1.0)), chi=chi,
            drag=float(t.get("drag", 0.003)),
            f_deg=float(t["f_deg"]) if "f_deg" in t else None,
            C_psi=float(t.get("C_psi", 0.3)), rao_file=str(t.get("rao_file", "")),
            description=str(t.get("description", "")),
        )
    except SeaStateError as exc:
        raise SeaStateError(f"{origin}: {exc}") from None


def seas_from_toml(path: Path) -> list[SeaState]:
    """All sea states of a TOML file in the shipped schema."""
    return tables_of(path, "sea", "sea-state", SeaStateError,
                     lambda t, origin: sea_from_table(t, origin=origin))


@lru_cache(maxsize=1)
def _shipped() -> tuple[SeaState, ...]:
    return tuple(seas_from_toml(SEA_FILE))


def sea_names() -> list[str]:
    """Names of the shipped sea states."""
    return [s.name for s in _shipped()]


def load_sea(ref: str | Path) -> SeaState:
    """Resolve a sea-state name, a TOML path or ``PATH#NAME``."""
    return resolve(ref, _shipped(), seas_from_toml, "sea state", SeaStateError)


@lru_cache(maxsize=1)
def _table_4_2() -> tuple[tuple[str, float, float], ...]:
    rows = read_toml(SEA_FILE, "sea-state", SeaStateError).get("equivalent_rudder", [])
    return tuple((r["series"], float(r["gamma_T_deg"]), float(r["f_deg"])) for r in rows)


def table_4_2_f_deg(ship_name: str, gamma_T: float) -> float | None:
    """f(gamma_A) (deg) of Table 4.2 for an E-series ship at gamma_T (rad), if tabulated."""
    for series, g_deg, f in _table_4_2():
        if ship_name.startswith(series + "-") and abs(g_deg * DEG - gamma_T) < 1e-6:
            return f
    return None
