"""Helpers shared by the command modules: user errors, JSON output, number lists."""

from __future__ import annotations

import json

__all__ = ["CheckFailed", "_print_json", "_floats"]


class CheckFailed(Exception):
    """A check the user asked for failed (exit code 1)."""


def _print_json(obj) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False, default=_json_default))


def _json_default(o):
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _floats(text: str, name: str):
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"{name} must be comma-separated numbers, got {text!r}") from None
    if not vals or any(not (v >= 0) for v in vals):
        raise ValueError(f"{name} must be numbers >= 0, got {text!r}")
    return vals
