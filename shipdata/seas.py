"""Named sea states (``shipdata/files/sea_states.toml``) and how a trial refers to one.

A sea state is referred to by name (``"standard"``) or by a TOML file path holding
one ``[[sea]]`` table (``PATH#NAME`` for a file with several), in the schema
documented at the top of the shipped file. Degrees live only in the file; the
returned :class:`sim.sea.SeaState` holds radians, and a ``rao_file`` is read here
(relative paths from the TOML file's folder, else the working folder) into the
state's ``rao`` table, so that the physics never opens a file.
"""

from __future__ import annotations

import csv
from functools import lru_cache
from pathlib import Path

from shiphandling.sim.sea import SeaState, SeaStateError
from shiphandling.sim.sea_spectra import SpectrumError, TabulatedRAO
from shiphandling.sim.units import DEG

from .toml_files import FILES, check_keys, resolve, tables_of

__all__ = ["load_sea", "sea_names", "sea_from_table", "seas_from_toml", "SEA_FILE",
           "read_rao_csv"]

SEA_FILE = FILES / "sea_states.toml"

_KEYS = {"name", "description", "wind_mps", "wind_dir_deg", "wave_height_m", "wave_period_s",
         "encounter_deg", "drag", "f_deg", "C_psi", "rao_file"}


def read_rao_csv(path: Path) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """A tabulated yaw RAO: CSV with numeric columns omega_radps, psi_per_zeta_radpm."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
        w = tuple(float(r["omega_radps"]) for r in rows)
        a = tuple(float(r["psi_per_zeta_radpm"]) for r in rows)
    except FileNotFoundError:
        raise SpectrumError(f"RAO file {str(path)!r} does not exist") from None
    except (KeyError, ValueError, TypeError) as exc:
        raise SpectrumError(
            f"RAO file {str(path)!r}: needs numeric columns omega_radps, psi_per_zeta_radpm ({exc})"
        ) from None
    TabulatedRAO(w, a)                     # validates the table, naming what is wrong
    return w, a


def _rao_path(ref: str, origin: str) -> Path:
    path = Path(ref)
    if not path.is_absolute():
        beside = Path(origin).parent / path
        if Path(origin).is_file() and beside.exists():
            return beside
    return path


def sea_from_table(t: dict, origin: str = "sea table") -> SeaState:
    """One ``[[sea]]`` TOML table to a SeaState; errors name the file, sea and key."""
    name = t.get("name")
    where = f"{origin}: sea state {name!r}"
    if not isinstance(name, str) or not name:
        raise SeaStateError(f"{origin}: a [[sea]] table is missing 'name'")
    check_keys(t, _KEYS, where, SeaStateError,
               required=("wind_mps", "wave_height_m", "encounter_deg"))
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
    rao_file = str(t.get("rao_file", ""))
    try:
        rao = read_rao_csv(_rao_path(rao_file, origin)) if rao_file else None
    except SpectrumError as exc:
        raise SeaStateError(f"{where}: {exc}") from None
    try:
        return SeaState(
            name=name, wind_mps=float(t["wind_mps"]), gamma_T=gamma_T, wave_height_m=H,
            wave_period_s=float(t.get("wave_period_s", 1.0)), chi=chi,
            drag=float(t.get("drag", 0.003)),
            f_deg=float(t["f_deg"]) if "f_deg" in t else None,
            C_psi=float(t.get("C_psi", 0.3)), rao_file=rao_file,
            description=str(t.get("description", "")), rao=rao,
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
