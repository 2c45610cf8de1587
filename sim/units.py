"""Units and angles, defined once for the whole project.

SI and radians inside; degrees only at the edges (files, screen, log columns),
where the name says so (``heading_deg``).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["DEG", "wrap_angle", "wrap_angles", "wrap_arg", "wrap_deg", "wrapped_deg"]

DEG = math.pi / 180.0
"""Radians per degree."""


def wrap_angle(a: float) -> float:
    """Angle wrapped to [-pi, pi) (rad)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def wrap_angles(a) -> np.ndarray:
    """Array version of :func:`wrap_angle`: every angle wrapped to [-pi, pi) (rad)."""
    return np.remainder(np.asarray(a, float) + np.pi, 2 * np.pi) - np.pi


def wrap_arg(rad):
    """Angles (rad) wrapped to (-pi, pi] by the complex argument, arg(e^(j a)) (the DP
    log's convention: +pi stays +pi)."""
    return np.angle(np.exp(1j * rad))


def wrapped_deg(rad) -> np.ndarray:
    """Angles (rad) to degrees in (-180, 180], by the complex argument (:func:`wrap_arg`)."""
    return np.degrees(wrap_arg(np.asarray(rad, float)))


def wrap_deg(deg):
    """Angles in degrees wrapped to [-180, 180) (floats or arrays)."""
    return (deg + 180.0) % 360.0 - 180.0
