"""Helpers shared by the command modules: user errors, JSON output, range-checked
numbers and number lists."""

from __future__ import annotations

import argparse
import json
import math

__all__ = ["CheckFailed", "_print_json", "_floats", "number"]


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


def _floats(text: str, name: str, maximum: float | None = None):
    """Comma-separated finite numbers >= 0 (and <= ``maximum``)."""
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"{name} must be comma-separated numbers, got {text!r}") from None
    if not vals or any(not (math.isfinite(v) and v >= 0) for v in vals):
        raise ValueError(f"{name} must be finite numbers >= 0, got {text!r}")
    if maximum is not None and max(vals) > maximum:
        raise ValueError(f"{name} must be at most {maximum:g}, got {text!r}")
    if len(vals) > 10_000:
        raise ValueError(f"{name}: at most 10000 values, got {len(vals)}")
    return vals


def number(kind=float, *, above=None, minimum=None, maximum=None, unit: str = ""):
    """An argparse ``type`` that accepts a finite ``kind`` (float or int) with
    value > ``above``, >= ``minimum``, <= ``maximum``; anything else is refused by
    argparse with the rule in the message (exit 2)."""
    u = f" {unit}" if unit else ""

    def parse(text: str):
        try:
            v = kind(text)
        except ValueError:
            what = "a whole number" if kind is int else "a number"
            raise argparse.ArgumentTypeError(f"must be {what}, got {text!r}") from None
        if kind is float and not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
        if above is not None and not v > above:
            raise argparse.ArgumentTypeError(f"must be > {above:g}{u}, got {text}")
        if minimum is not None and v < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum:g}{u}, got {text}")
        if maximum is not None and v > maximum:
            raise argparse.ArgumentTypeError(f"must be at most {maximum:g}{u}, got {text}")
        return v

    parse.__name__ = kind.__name__
    return parse
