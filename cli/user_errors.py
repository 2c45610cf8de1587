"""Which exceptions are a user's bad input (one line, exit 2) and which are bugs (their
traceback shows): main.py asks :func:`is_user_error`.

A user error is an OSError (a file or folder that is not there or cannot be written),
a file that does not parse (TOML, JSON, text encoding), or a ValueError the project
raised itself, with a ``raise`` statement of its own code: every message the project
writes for bad input (ProtocolError, SpecError, ... and plain ValueErrors naming the
argument). A ValueError raised inside a library (numpy's shapes, scipy's arguments)
or by a call of the project's that is not a ``raise`` is a bug, as a KeyError or a
TypeError is."""

from __future__ import annotations

import ast
import json
import tomllib
from functools import lru_cache
from pathlib import Path

__all__ = ["is_user_error", "raised_by_the_project"]

PACKAGE_ROOT = Path(__file__).resolve().parents[1]
PARSE_ERRORS = (tomllib.TOMLDecodeError, json.JSONDecodeError, UnicodeDecodeError)


@lru_cache(maxsize=256)
def _raise_lines(path: str) -> frozenset[int]:
    """Every line of ``path`` inside a ``raise`` statement."""
    try:
        tree = ast.parse(Path(path).read_text(encoding="utf-8"))
    except (OSError, SyntaxError, ValueError):
        return frozenset()
    return frozenset(line for node in ast.walk(tree) if isinstance(node, ast.Raise)
                     for line in range(node.lineno, (node.end_lineno or node.lineno) + 1))


def raised_by_the_project(exc: BaseException) -> bool:
    """Whether ``exc`` was raised by a ``raise`` statement in the project's own code."""
    tb = exc.__traceback__
    if tb is None:
        return False
    while tb.tb_next is not None:
        tb = tb.tb_next
    path = Path(tb.tb_frame.f_code.co_filename).resolve()
    if PACKAGE_ROOT not in path.parents or ".venv" in path.parts:
        return False
    return tb.tb_lineno in _raise_lines(str(path))


def is_user_error(exc: BaseException) -> bool:
    """Bad input (exit 2, one line) rather than a bug (module docstring)."""
    if isinstance(exc, (OSError, *PARSE_ERRORS)):
        return True
    return isinstance(exc, ValueError) and raised_by_the_project(exc)
