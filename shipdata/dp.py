"""Shipped DP vessels, thruster layouts and weather, and how a trial refers to them.

Each is referred to by a shipped name or by a TOML file path (``PATH#NAME`` for a
file holding several): vessels are ``[[vessel]]`` tables of
``shipdata/files/dp_vessels.toml``, weather ``[[weather]]`` tables of
``shipdata/files/dp_weather.toml``; a layout is one file of ``[[thruster]]`` tables
(:func:`load_layout`: x, y, center_deg, optional theta_max_deg, thrust_max,
slew_rate_max_degps, thrust_rate_max). Degrees live only in the files.

The explicit allocator's regions can be stored and reloaded (:func:`save_regions`,
:func:`load_regions`, ``allocation regions --save``).
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from shiphandling.sim.dp.allocation import ExplicitAllocator, make_allocator
from shiphandling.sim.dp.thrusters import LayoutError, ThrusterLayout
from shiphandling.sim.dp.vessel import Environment, VesselError, VesselParams

from .thruster_tables import thruster_from_table
from .toml_files import FILES, check_keys, read_toml, resolve, tables_of

__all__ = ["load_vessel", "load_weather", "load_dp_layout", "load_layout", "vessel_names",
           "weather_names", "layout_names", "VESSEL_FILE", "WEATHER_FILE", "LAYOUT_FILES",
           "TABLE_1_FILE", "save_regions", "load_regions", "allocator_with_cache"]

VESSEL_FILE = FILES / "dp_vessels.toml"
WEATHER_FILE = FILES / "dp_weather.toml"
TABLE_1_FILE = FILES / "thrusters_table1.toml"
LAYOUT_FILES = {"dp60": FILES / "thrusters_dp60.toml", "table1": TABLE_1_FILE}
_VESSEL_KEYS = {"name", "description", "M", "D", "length_m", "beam_m", "tau_max",
                "thrust_max_N", "force_unit_N"}
_WEATHER_KEYS = {"name", "description", "wind_mps", "wind_from_deg", "current_mps",
                 "current_to_deg", "drag_area_m2", "rho_air", "gust_drag",
                 "current_variation_mps", "current_time_s"}


def _checked(table: dict, origin: str, keys: set, what: str) -> dict:
    name = table.get("name")
    if not isinstance(name, str) or not name:
        raise VesselError(f"{origin}: a [[{what}]] table has no name")
    check_keys(table, keys, f"{origin}: {what} {name!r}", VesselError)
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


def load_layout(path: Path | str | None = None) -> ThrusterLayout:
    """A layout TOML (``[[thruster]]`` tables, module docstring); default Table 1."""
    path = Path(path) if path else TABLE_1_FILE
    data = read_toml(path, "layout", LayoutError)
    tables = data.get("thruster", [])
    out = tuple(thruster_from_table(t, f"{path}: thruster[{i}]", i)
                for i, t in enumerate(tables, start=1))
    return ThrusterLayout(out, str(data.get("name", path.stem)))


def save_regions(alloc: ExplicitAllocator, path: Path) -> Path:
    """Store an explicit allocator's regions (.npz) with the layout they were built for."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, M=alloc.M, H=np.array(alloc.H, dtype=object),
             active=np.array([list(a) for a in alloc.active], dtype=object),
             A=alloc.layout.A, G=alloc.layout.G)
    return path


def load_regions(layout: ThrusterLayout, path: Path) -> ExplicitAllocator:
    """Regions stored by :func:`save_regions`; LayoutError if built for another layout."""
    data = np.load(Path(path), allow_pickle=True)
    if not (np.allclose(data["A"], layout.A) and data["G"].shape == layout.G.shape
            and np.allclose(data["G"], layout.G)):
        raise LayoutError(f"{path}: regions were built for another layout or sector angle")
    return ExplicitAllocator(layout, list(data["H"]), data["M"],
                             [tuple(a) for a in data["active"]])


def allocator_with_cache(method: str, layout: ThrusterLayout, cache: Path | None = None):
    """:func:`sim.dp.allocation.make_allocator`, with an explicit allocator's regions
    loaded from ``cache`` when it exists (and stored there when built)."""
    if method == "explicit" and cache is not None:
        if Path(cache).exists():
            return load_regions(layout, cache)
        alloc = make_allocator(method, layout)
        save_regions(alloc, cache)
        return alloc
    return make_allocator(method, layout)
