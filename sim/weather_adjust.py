"""Weather-adjust elements of an autopilot (Hasegawa 1982, ch. 5, Fig. 5.4): the block
between the PD law's output delta** and the commanded rudder delta* (Fig. 5.11).

All take the width ``a`` (half-width, in the unit of the signal, rad inside):

- dead band: delta* = 0 for |x| <= a, x - a sign(x) outside (slope 1);
- backlash: the output stays put until the input has moved more than a away from
  it, then follows at distance a (play of total width 2a; python-control's
  ``friction_backlash_nonlinearity(2 a)``);
- dual gain: gain ``n`` (low gain) for |x| <= a and 1 outside, y = n x inside and
  y = x outside (gain switching, the form that the seed's steering-reduction ratio
  (5.12) describes).

Each element has ``__call__(x)`` (one sample, stateful for backlash) and works on
numpy arrays element-wise (one state per trial for batch runs).
"""

from __future__ import annotations

import numpy as np

__all__ = ["DeadBand", "Backlash", "DualGain", "make_weather_adjust", "WEATHER_ADJUST_KINDS"]

WEATHER_ADJUST_KINDS = ("deadband", "backlash", "dualgain")


class DeadBand:
    kind = "deadband"

    def __init__(self, a: float):
        if not a > 0:
            raise ValueError(f"weather-adjust width must be > 0, got {a!r}")
        self.a = float(a)

    def reset(self):
        pass

    def __call__(self, x):
        return np.sign(x) * np.maximum(np.abs(x) - self.a, 0.0) if isinstance(x, np.ndarray) \
            else (0.0 if abs(x) <= self.a else x - self.a * (1.0 if x > 0 else -1.0))

    def params(self) -> dict:
        return {"kind": self.kind, "a": self.a}


class DualGain(DeadBand):
    kind = "dualgain"

    def __init__(self, a: float, n: float = 0.1):
        super().__init__(a)
        if not 0 <= n < 1:
            raise ValueError(f"dual-gain low gain n must be in [0, 1), got {n!r}")
        self.n = float(n)

    def __call__(self, x):
        if isinstance(x, np.ndarray):
            return np.where(np.abs(x) <= self.a, self.n * x, x)
        return self.n * x if abs(x) <= self.a else x

    def params(self) -> dict:
        return {"kind": self.kind, "a": self.a, "n": self.n}


class Backlash(DeadBand):
    kind = "backlash"

    def __init__(self, a: float):
        super().__init__(a)
        self.reset()

    def reset(self):
        self.y = None

    def __call__(self, x):
        if self.y is None:
            self.y = np.zeros_like(x) if isinstance(x, np.ndarray) else 0.0
        if isinstance(x, np.ndarray):
            self.y = np.clip(self.y, x - self.a, x + self.a)
        else:
            self.y = min(max(self.y, x - self.a), x + self.a)
        return self.y


def make_weather_adjust(kind: str, a: float, n: float = 0.1):
    if kind == "deadband":
        return DeadBand(a)
    if kind == "backlash":
        return Backlash(a)
    if kind == "dualgain":
        return DualGain(a, n)
    raise ValueError(f"unknown weather adjust {kind!r}; known: {', '.join(WEATHER_ADJUST_KINDS)}")
