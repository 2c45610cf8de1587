"""Units and angles, defined once for the whole project.

SI and radians inside; degrees only at the edges (files, screen, log columns),
where the name says so (``heading_deg``).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["DEG", "wrap_angle", "wrap_angles", "wrapped_deg"]

DEG = math.pi / 180.0
"""Radians per degree."""


def wrap_angle(a: float) -> float:
    """Angle wrapped to [-pi, pi) (rad)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def wrap_angles(a) -> np.ndarray:
    """Array version of :func:`wrap_angle`: every angle wrapped to [-pi, pi) (rad)."""
    return np.remainder(np.asarray(a, float) + np.pi, 2 * np.pi) - np.pi


def wrapped_deg(rad) -> np.ndarray:
    """Angles (rad) to degrees in (-180, 180], by the complex argument (the DP log's
    convention: +180 stays +180)."""
    return np.degrees(np.angle(np.exp(1j * np.asarray(rad, float))))
