"""Shared handling of the project's TOML data files: reading with clear errors and
resolving a reference that is a shipped name, a file path, or ``PATH#NAME``."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Callable, Sequence, TypeVar

__all__ = ["read_toml", "tables_of", "resolve", "FILES"]

T = TypeVar("T")

FILES = Path(__file__).with_name("files")
"""The folder of the shipped data files."""


def read_toml(path: Path, what: str, error: type[Exception]) -> dict:
    """Parse ``path``; missing or malformed files raise ``error`` naming the file."""
    try:
        return tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise error(f"{what} file {str(path)!r} does not exist") from None
    except IsADirectoryError:
        raise error(f"{what} file {str(path)!r} is a folder, not a TOML file") from None
    except UnicodeDecodeError as exc:
        raise error(f"{what} file {str(path)!r} is not UTF-8 text (a binary file? byte "
                    f"{exc.start} is 0x{exc.object[exc.start]:02x})") from None
    except OSError as exc:
        raise error(f"{what} file {str(path)!r} cannot be read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{what} file {str(path)!r} is not valid TOML: {exc}") from None


def check_keys(table: dict, known, where: str, error: type[Exception], required=(),
               list_known: bool = True) -> None:
    """``error`` naming ``where`` when ``table`` has a key outside ``known`` (with the
    known ones unless ``list_known`` is False) or lacks one of ``required``: the one key
    check of the data files' tables."""
    unknown = sorted(set(table) - set(known))
    if unknown:
        raise error(f"{where}: unknown key(s) {unknown}"
                    + (f"; known: {sorted(known)}" if list_known else ""))
    missing = sorted(set(required) - set(table))
    if missing:
        raise error(f"{where}: missing key(s) {missing}")


def tables_of(path: Path, key: str, what: str, error: type[Exception],
              convert: Callable[[dict, str], T]) -> list[T]:
    """All ``[[key]]`` tables of a file, each converted by ``convert(table, origin)``."""
    tables = read_toml(path, what, error).get(key)
    if not isinstance(tables, list) or not tables:
        raise error(f"{what} file {str(path)!r} has no [[{key}]] table")
    return [convert(t, str(path)) for t in tables]


def resolve(ref, shipped: Sequence[T], load_file: Callable[[Path], list[T]], what: str,
            error: type[Exception]) -> T:
    """A shipped item by name, the single item of a TOML file, or ``PATH#NAME``.

    Items have a ``name`` attribute. An unknown name lists the known ones.
    """
    ref_str = str(ref)
    by_name = {item.name: item for item in shipped}
    if ref_str in by_name:
        return by_name[ref_str]
    path_part, _, wanted = ref_str.partition("#")
    if path_part.endswith(".toml") or Path(path_part).is_file():
        items = load_file(Path(path_part))
        names = [i.name for i in items]
        if wanted:
            if wanted not in names:
                raise error(f"{what} {wanted!r} not in {path_part!r}; it holds {names}")
            return items[names.index(wanted)]
        if len(items) > 1:
            raise error(f"{path_part!r} holds several {what}s {names}; use PATH#NAME")
        return items[0]
    raise error(f"unknown {what} {ref_str!r}; known: {', '.join(by_name)} "
                "(or give a TOML file path)")
