"""Shipped DP vessels, thruster layouts and weather, and how a trial refers to them.

Each is referred to by a shipped name or by a TOML file path (``PATH#NAME`` for a
file holding several): vessels are ``[[vessel]]`` tables of
``sim/data/dp_vessels.toml``, weather ``[[weather]]`` tables of
``sim/data/dp_weather.toml``; a layout is one file of ``[[thruster]]`` tables
(sim.thrusters.load_layout). Degrees live only in the files.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from .catalog_files import resolve, tables_of
from .thrusters import TABLE_1_FILE, LayoutError, ThrusterLayout, load_layout
from .vessel import Environment, VesselError, VesselParams

__all__ = ["load_vessel", "load_weather", "load_dp_layout", "vessel_names", "weather_names",
           "layout_names", "VESSEL_FILE", "WEATHER_FILE", "LAYOUT_FILES"]

DATA = Path(__file__).with_name("data")
VESSEL_FILE = DATA / "dp_vessels.toml"
WEATHER_FILE = DATA / "dp_weather.toml"
LAYOUT_FILES = {"dp60": DATA / "thrusters_dp60.toml", "table1": TABLE_1_FILE}
_VESSEL_KEYS = {"name", "description", "M", "D", "length_m", "beam_m", "tau_max",
                "thrust_max_N", "force_unit_N"}
_WEATHER_KEYS = {"name", "description", "wind_mps", "wind_from_deg", "current_mps",
                 "current_to_deg", "drag_area_m2", "rho_air", "gust_drag",
                 "current_variation_mps", "current_time_s"}


def _checked(table: dict, origin: str, keys: set, what: str) -> dict:
    name = table.get("name")
    if not isinstance(name, str) or not name:
        raise VesselError(f"{origin}: a [[{what}]] table has no name")
    bad = sorted(set(table) - keys)
    if bad:
        raise VesselError(f"{origin}: {what} {name!r}: unknown key(s) {bad}; known: {sorted(keys)}")
    return dict(table)


def vessel_from_table(t: dict, origin: str = "vessel table") -> VesselParams:
    t = _checked(t, origin, _VESSEL_KEYS, "vessel")
    for k in ("M", "D", "tau_max"):
        if k in t:
            if not isinstance(t[k], list):
                raise VesselError(f"{origin}: vessel {t['name']!r}: {k} must be a list of three "
                                  f"numbers, got {t[k]!r}")
            t[k] = tuple(t[k])
    return VesselParams(**t)


def weather_from_table(t: dict, origin: str = "weather table") -> Environment:
    return Environment(**_checked(t, origin, _WEATHER_KEYS, "weather"))


@lru_cache(maxsize=1)
def _vessels() -> tuple[VesselParams, ...]:
    return tuple(tables_of(VESSEL_FILE, "vessel", "vessel", VesselError, vessel_from_table))


@lru_cache(maxsize=1)
def _weathers() -> tuple[Environment, ...]:
    return tuple(tables_of(WEATHER_FILE, "weather", "weather", VesselError, weather_from_table))


def vessel_names() -> list[str]:
    return [v.name for v in _vessels()]


def weather_names() -> list[str]:
    return [w.name for w in _weathers()]


def layout_names() -> list[str]:
    return list(LAYOUT_FILES)


def load_vessel(ref) -> VesselParams:
    """A shipped vessel by name, or a TOML file's ``[[vessel]]`` (``PATH#NAME``)."""
    return resolve(ref, _vessels(), lambda p: tables_of(p, "vessel", "vessel", VesselError,
                                                        vessel_from_table),
                   "vessel", VesselError)


def load_weather(ref) -> Environment:
    """Shipped weather by name, or a TOML file's ``[[weather]]`` (``PATH#NAME``)."""
    return resolve(ref, _weathers(), lambda p: tables_of(p, "weather", "weather", VesselError,
                                                         weather_from_table),
                   "weather", VesselError)


def load_dp_layout(ref) -> ThrusterLayout:
    """A shipped layout by name (``dp60``, ``table1``) or a layout TOML path."""
    ref = str(ref)
    if ref in LAYOUT_FILES:
        return load_layout(LAYOUT_FILES[ref])
    if ref.endswith(".toml") or Path(ref).is_file():
        return load_layout(ref)
    raise LayoutError(f"unknown thruster layout {ref!r}; known: {', '.join(LAYOUT_FILES)} "
                      "(or give a TOML file path)")
