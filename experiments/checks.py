"""Protocol checking helpers shared by the protocol reader and the trial kinds: the
error type, numbers with ranges, booleans, unknown keys, file references."""

from __future__ import annotations

import math
from pathlib import Path

__all__ = ["ProtocolError", "number", "boolean", "unknown_keys", "require_name", "file_ref",
           "check_timing"]


class ProtocolError(ValueError):
    """A protocol file is malformed; the message names the file, block, trial and key."""


MAGNITUDE = 1e12
"""No protocol number (other than an integer seed) is this large: ``1e300`` is a typo."""


def number(where: str, key: str, value, *, minimum=None, strict=False, integer=False,
           maximum=None):
    """``value`` if it is a finite number (an integer when ``integer``) at or above
    ``minimum`` (above when ``strict``) and at most ``maximum``, else ProtocolError
    naming the key. Floats beyond +-:data:`MAGNITUDE` are refused whatever the bounds."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ProtocolError(f"{where}: {key} must be a finite number, got {value!r}")
    if integer and not isinstance(value, int):
        raise ProtocolError(f"{where}: {key} must be an integer, got {value!r}")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        raise ProtocolError(f"{where}: {key} must be {'>' if strict else '>='} {minimum}, "
                            f"got {value!r}")
    if maximum is not None and value > maximum:
        raise ProtocolError(f"{where}: {key} must be <= {maximum}, got {value!r}")
    if isinstance(value, float) and abs(value) > MAGNITUDE:
        raise ProtocolError(f"{where}: {key} = {value!r} is beyond any sensible value "
                            f"(|{key}| <= {MAGNITUDE:g})")
    return value


def boolean(where: str, key: str, value) -> bool:
    """``value`` if it is a TOML boolean (true/false), else ProtocolError: text such as
    ``"no"`` is refused, not coerced."""
    if not isinstance(value, bool):
        raise ProtocolError(f"{where}: {key} must be true or false (a TOML boolean, no quotes), "
                            f"got {value!r}")
    return value


def unknown_keys(where: str, table: dict, known: set) -> None:
    if not isinstance(table, dict):
        raise ProtocolError(f"{where} must be a table (keys = values under a [header]), got "
                            f"the {type(table).__name__} {table!r}")
    bad = sorted(set(table) - set(known))
    if bad:
        raise ProtocolError(f"{where}: unknown key(s) {bad}; known: {sorted(known)}")


def require_name(where: str, table: dict) -> str:
    if not isinstance(table.get("name"), str) or not table["name"]:
        raise ProtocolError(f"{where}: missing key 'name'")
    return table["name"]


def file_ref(ref, base: Path) -> str:
    """A shipped name as it is; a TOML path (or ``PATH#NAME``) relative to the protocol."""
    path, sep, name = str(ref).partition("#")
    return str(base / path) + sep + name if path.endswith(".toml") else str(ref)


def check_timing(where: str, t: dict) -> None:
    """name, duration_s > 0, 0 <= run_in_s < duration_s, an integer seed >= 0."""
    require_name(where, t)
    duration = number(where, "duration_s", t["duration_s"], minimum=0, strict=True)
    run_in = number(where, "run_in_s", t["run_in_s"], minimum=0)
    if run_in >= duration:
        raise ProtocolError(f"{where}: run_in_s ({run_in}) must be shorter than "
                            f"duration_s ({duration})")
    if "seed" in t:
        number(where, "seed", t["seed"], minimum=0, integer=True)
