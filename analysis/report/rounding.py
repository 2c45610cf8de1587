"""Numbers rounded to what they can carry: an estimate with an interval is printed to
the decimal of its interval's half-width at two significant digits (0.1764 [0.152,
0.200] -> 0.176 [0.152, 0.200]; -0.003631 [-0.052, 0.045] -> -0.004 [-0.052, 0.045]),
for the study page and the terminal alike."""

from __future__ import annotations

import math

__all__ = ["decimals_for", "with_interval", "interval_text", "rounded"]


def decimals_for(half_width: float, digits: int = 2, most: int = 6) -> int:
    """Decimals that show ``half_width`` to ``digits`` significant digits (0 at least,
    ``most`` at most)."""
    if not (math.isfinite(half_width) and half_width > 0):
        return 3
    return int(min(most, max(0, digits - 1 - math.floor(math.log10(half_width)))))


def rounded(value: float, decimals: int) -> str:
    """``value`` to ``decimals`` places, '-' for NaN/None, no '-0.000'."""
    if value is None or not math.isfinite(value):
        return "-"
    text = f"{value:.{decimals}f}"
    return text[1:] if text.startswith("-") and float(text) == 0 else text


def with_interval(mean: float, lo: float, hi: float, digits: int = 2,
                  fallback_decimals: int = 3) -> tuple[str, str]:
    """``(mean, "[lo, hi]")`` rounded to the interval's precision; without an interval
    (NaN bounds) the mean to ``fallback_decimals`` places and an empty interval."""
    if lo is None or hi is None or not (math.isfinite(lo) and math.isfinite(hi)):
        return rounded(mean, fallback_decimals), ""
    d = decimals_for(0.5 * (hi - lo), digits)
    return rounded(mean, d), f"[{rounded(lo, d)}, {rounded(hi, d)}]"


def interval_text(mean: float, lo: float, hi: float, digits: int = 2) -> str:
    """``"mean [lo, hi]"`` in one string, rounded as :func:`with_interval` rounds."""
    return " ".join(with_interval(mean, lo, hi, digits)).strip()
