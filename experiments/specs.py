"""Trial specs of every kind, rebuilt from a sidecar's ``spec`` dict."""

from __future__ import annotations

from .dp_spec import DPTrialSpec
from .trial_spec import TrialSpec

__all__ = ["spec_from_dict", "SPEC_KINDS"]

SPEC_KINDS = {"course": TrialSpec, "dp": DPTrialSpec}


def spec_from_dict(d: dict):
    """A TrialSpec or DPTrialSpec from ``to_dict()`` output (older sidecars: course)."""
    kind = d.get("kind", "course")
    if kind not in SPEC_KINDS:
        raise ValueError(f"unknown trial kind {kind!r} in sidecar; known: {', '.join(SPEC_KINDS)}")
    return SPEC_KINDS[kind].from_dict(d)
