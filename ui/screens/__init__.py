"""The trial screens of the station, one per kind of trial; :func:`screen_for` finds a
spec's screen through its kind (``TrialKind.screen = "module:Class"``)."""

from __future__ import annotations

import importlib

from shiphandling.experiments import kinds

__all__ = ["screen_for"]


def screen_for(spec):
    """The screen class of ``spec``'s kind; ValueError if the kind has none."""
    kind = kinds.kind_of(spec)
    if not kind.screen:
        raise ValueError(f"trials of kind {kind.name!r} have no station screen; run them "
                         "headless with `simulate`")
    module, _, name = kind.screen.partition(":")
    return getattr(importlib.import_module(module), name)
