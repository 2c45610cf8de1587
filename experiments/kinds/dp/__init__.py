"""The dynamic-positioning kind of trial (registered on import)."""

from ..registry import register
from .kind import DP, DPKind

__all__ = ["DP", "DPKind"]

register(DP)
