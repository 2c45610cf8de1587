"""Ship presets: the TOML schema of ``shipdata/files/ships.toml`` and how names resolve.

A ship is referred to by a preset name (``"E10-10"``), by a TOML file path holding
one ``[[ship]]`` table, or by ``PATH#NAME`` for a file holding several. The schema
is documented at the top of the shipped file. Degrees appear only here, at the
edge; :class:`sim.ship.ShipParams` is in SI and radians.

A ship with a ``hull`` gets that hull's equivalent-rudder coefficients of Table 4.2
(the ``[[wind_coefficient]]`` rows of its own file, else of the shipped file) in
``ShipParams.wind_f_deg``, so the disturbance never looks a ship up by name.
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

from shiphandling.sim.ship import ShipParamError, ShipParams, alpha_from_loop_width
from shiphandling.sim.units import DEG

from .toml_files import FILES, read_toml, resolve, tables_of

__all__ = [
    "PRESET_FILE",
    "preset_names",
    "load_ship",
    "all_presets",
    "steering_gears",
    "ships_from_toml",
    "legacy_wind_f_deg",
]

PRESET_FILE = FILES / "ships.toml"

_COMMON = {"name", "series", "source", "note", "TE", "rate_max_degps", "rudder_max_deg",
           "pumps", "L", "V", "V_disturbance", "hull"}
_DIMENSIONAL = {"K", "T1", "T2", "T3"}
_NONDIMENSIONAL = {"K_nd", "T1_nd", "T2_nd", "T3_nd", "L_over_V"}
_CUBIC = {"alpha", "alpha_nd_deg", "loop_width_deg"}


def _number(where: str, key: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ShipParamError(f"{where}: field {key!r} must be a number, got {value!r}")
    if not math.isfinite(value):
        raise ShipParamError(f"{where}: field {key!r} must be finite, got {value!r}")
    return float(value)


def ship_from_table(table: dict, origin: str = "ship table",
                    wind_rows: dict | None = None) -> ShipParams:
    """Convert one ``[[ship]]`` TOML table into :class:`ShipParams`.

    ``wind_rows`` maps a hull name to its Table 4.2 (gamma_T rad, f deg) pairs.
    Raises ShipParamError naming the file/ship and the offending field.
    """
    name = table.get("name")
    where = f"{origin}: ship {name!r}" if name else origin
    if not isinstance(name, str) or not name:
        raise ShipParamError(f"{origin}: a [[ship]] table is missing field 'name'")
    keys = set(table)
    unknown = keys - _COMMON - _DIMENSIONAL - _NONDIMENSIONAL - _CUBIC
    if unknown:
        raise ShipParamError(f"{where}: unknown field(s) {sorted(unknown)}")
    is_dim = bool(keys & _DIMENSIONAL)
    is_nd = bool(keys & _NONDIMENSIONAL)
    if is_dim == is_nd:
        raise ShipParamError(
            f"{where}: give either K, T1, T2, T3 (dimensional) or "
            "K_nd, T1_nd, T2_nd, T3_nd, L_over_V (nondimensional)"
        )
    needed = (_DIMENSIONAL if is_dim else _NONDIMENSIONAL) | {"TE", "rate_max_degps"}
    missing = needed - keys
    if missing:
        raise ShipParamError(f"{where}: missing field(s) {sorted(missing)}")
    cubic = keys & _CUBIC
    if len(cubic) != 1:
        raise ShipParamError(
            f"{where}: give exactly one of alpha, alpha_nd_deg, loop_width_deg (got {sorted(cubic)})"
        )
    num = {k: _number(where, k, v) for k, v in table.items()
           if k not in ("name", "series", "source", "note", "pumps", "hull")}
    pumps = table.get("pumps", 1)
    gear = dict(
        TE=num["TE"],
        rate_max=num["rate_max_degps"] * DEG,
        rudder_max=num.get("rudder_max_deg", 35.0) * DEG,
        pumps=pumps,
        note=str(table.get("note", "")),
        wind_f_deg=_hull_rows(where, table.get("hull"), wind_rows),
    )
    if is_dim:
        K = num["K"]
        L = num.get("L", 100.0)
        V = num.get("V", 10.0)
        alpha = _alpha(where, num, K)
        return ShipParams(name=name, K=K, T1=num["T1"], T2=num["T2"], T3=num["T3"],
                          alpha=alpha, L=L, V=V, V_disturbance=num.get("V_disturbance"),
                          **gear)
    L_over_V = num["L_over_V"]
    if L_over_V <= 0:
        raise ShipParamError(f"{where}: field 'L_over_V' must be > 0 s, got {L_over_V!r}")
    if "loop_width_deg" in cubic:
        # alpha' in rad^-2 from the nondimensional steady turn, then in deg^-2
        alpha_nd = _alpha(where, num, num["K_nd"]) * DEG**2
    else:
        alpha_nd = num.get("alpha_nd_deg", 0.0)
        if "alpha" in cubic:
            alpha_nd = num["alpha"] * DEG**2 / L_over_V**2
    return ShipParams.from_nondimensional(
        name, K_nd=num["K_nd"], T1_nd=num["T1_nd"], T2_nd=num["T2_nd"], T3_nd=num["T3_nd"],
        alpha_nd_deg=alpha_nd, L_over_V=L_over_V, L=num.get("L"), V=num.get("V"),
        V_disturbance=num.get("V_disturbance"), **gear,
    )


def _alpha(where: str, num: dict, K: float) -> float:
    """alpha from a table's cubic field, in the units that go with K's.

    With a dimensional K (1/s) this is alpha in s^2; with K' it is alpha' in rad^-2.
    """
    if "alpha" in num:
        return num["alpha"]
    if "alpha_nd_deg" in num:
        raise ShipParamError(f"{where}: alpha_nd_deg needs the nondimensional form")
    width = num["loop_width_deg"]
    if width < 0:
        raise ShipParamError(f"{where}: field 'loop_width_deg' must be >= 0 deg, got {width!r}")
    if K == 0:
        raise ShipParamError(f"{where}: field 'K' must be non-zero (1/s), got {K!r}")
    return alpha_from_loop_width(K, width * DEG)


def _hull_rows(where: str, hull, wind_rows: dict | None) -> tuple[tuple[float, float], ...]:
    if hull is None:
        return ()
    if not isinstance(hull, str) or not hull:
        raise ShipParamError(f"{where}: field 'hull' must be a name, got {hull!r}")
    rows = (wind_rows if wind_rows is not None else {}).get(hull)
    if rows is None:
        rows = _shipped_wind_rows().get(hull)
    if rows is None:
        raise ShipParamError(f"{where}: hull {hull!r} has no [[wind_coefficient]] rows")
    return rows


def _wind_rows(path: Path) -> dict[str, tuple[tuple[float, float], ...]]:
    """The ``[[wind_coefficient]]`` rows (Table 4.2) of a ships file, by hull."""
    out: dict[str, list] = {}
    for i, r in enumerate(read_toml(path, "ship", ShipParamError).get("wind_coefficient", []), 1):
        where = f"{path}: wind_coefficient[{i}]"
        if not isinstance(r, dict) or set(r) != {"hull", "gamma_T_deg", "f_deg"}:
            raise ShipParamError(f"{where}: needs exactly hull, gamma_T_deg, f_deg")
        out.setdefault(str(r["hull"]), []).append(
            (_number(where, "gamma_T_deg", r["gamma_T_deg"]) * DEG,
             _number(where, "f_deg", r["f_deg"])))
    return {k: tuple(v) for k, v in out.items()}


@lru_cache(maxsize=1)
def _shipped_wind_rows() -> dict[str, tuple[tuple[float, float], ...]]:
    return _wind_rows(PRESET_FILE)


def ships_from_toml(path: Path) -> list[ShipParams]:
    """All ships of a TOML file in the preset schema."""
    rows = _wind_rows(path)
    return tables_of(path, "ship", "ship", ShipParamError,
                     lambda t, origin: ship_from_table(t, origin=origin, wind_rows=rows))


def legacy_wind_f_deg(name: str) -> tuple[tuple[float, float], ...]:
    """The Table 4.2 rows that sidecars of format 1 applied to a ship by its name
    (``E10-...`` took hull ``E10``); used only to read those sidecars as written."""
    rows = _shipped_wind_rows()
    hull = name.split("-")[0]
    return rows.get(hull, ()) if name.startswith(hull + "-") else ()


@lru_cache(maxsize=1)
def _shipped() -> tuple[ShipParams, ...]:
    return tuple(ships_from_toml(PRESET_FILE))


def all_presets() -> list[ShipParams]:
    """Every shipped preset, in file order."""
    return list(_shipped())


def preset_names() -> list[str]:
    """Names of the shipped presets, in file order."""
    return [s.name for s in _shipped()]


def load_ship(ref: str | Path) -> ShipParams:
    """Resolve a preset name, a TOML path, or ``PATH#NAME`` to a ship.

    Raises ShipParamError for an unknown name (listing the known ones) or a bad file.
    """
    return resolve(ref, _shipped(), ships_from_toml, "ship", ShipParamError)


def steering_gears() -> list[dict]:
    """The steering gears of Table 2.1: number, kind, TE (s), rate_max (rad/s)."""
    data = read_toml(PRESET_FILE, "ship", ShipParamError)
    return [
        {"number": g["number"], "kind": g["kind"], "TE": float(g["TE"]),
         "rate_max": float(g["rate_max_degps"]) * DEG}
        for g in data.get("steering_gear", [])
    ]
