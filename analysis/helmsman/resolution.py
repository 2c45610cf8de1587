"""How finely a trial resolves the helmsman's describing function (2.6), and how long a
trial must be to resolve a loop that crosses over at a given frequency.

The Welch segment sets the frequency resolution d_omega = 2 pi / (segment length) and
the estimate is reported from the third bin up (the first two leak the heading
error's steep low-frequency spectrum through the Hann main lobe). The segment is
chosen from the trial and the ship:

- at most a third of the analysed record (nine 75 %-overlapped segments, about five
  equivalent averages): the resolution then grows with the trial, so a 20-minute
  trial resolves lower frequencies, with less smoothing bias, than a 10-minute one;
- no longer than needed to put the ship's minimum-lead frequency omega_theta_c
  (ch. 2.3.2: helmsmen put the crossover there) at the ``SHIP_BIN``-th bin, so long
  trials buy averages once the resolution is fine enough.

Measured on the project's simulator (A10-10, heavy sea, 20 seeds, no remnant; see
the table in docs/analysis.md): fixed 205-s segments gave worst gain errors of 1.1 dB (McRuer
form) and 1.7 dB (PID form) at the two lowest bins of 10-minute trials and did not
improve on 20-minute ones; with this rule every bin whose 95 % band lies within
+-1 dB is within 1 dB of the truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["Resolution", "choose_segment", "segment_resolution", "needed_trial_s",
           "crossover_segment", "MIN_RECORD_SEGMENTS", "FIRST_BIN",
           "SHIP_BIN", "SEGMENTS_PER_RECORD", "CROSSOVER_MARGIN"]

FIRST_BIN = 3
"""Lowest reported Welch bin (k >= 3)."""

SHIP_BIN = 8
"""The segment need not be longer than one putting omega_theta_c at this bin."""

SEGMENTS_PER_RECORD = 2.5
"""The segment is at most the analysed record over this (2.5: seven 75 %-overlapped
segments, about four equivalent averages)."""

CROSSOVER_MARGIN = 1.5
"""A crossover is resolved when it lies at least this factor above the lowest bin (so
that bins on both sides of it exist)."""

MIN_SEGMENT_S = 20.0


@dataclass(frozen=True)
class Resolution:
    """The chosen segment (samples and seconds), the lowest reported frequency (rad/s)
    and why this segment (``record``: a third of the record; ``ship``: fine enough for
    the ship; ``explicit``: asked for; ``crossover``: long enough for a crossover that the
    first estimate put below its band, :func:`crossover_segment`)."""

    nperseg: int
    segment_s: float
    lowest_rad_s: float
    chosen_by: str

    def to_dict(self) -> dict:
        return {"nperseg": self.nperseg, "segment_s": self.segment_s,
                "lowest_rad_s": self.lowest_rad_s, "chosen_by": self.chosen_by}


def segment_resolution(nperseg: int, dt: float, why: str) -> Resolution:
    """The Resolution of a Welch segment of ``nperseg`` samples every ``dt`` s."""
    seg = nperseg * dt
    return Resolution(nperseg, seg, FIRST_BIN * 2 * math.pi / seg, why)


def choose_segment(n: int, dt: float, omega_ship: float | None = None,
                   segment_s: float | None = None) -> Resolution:
    """The Welch segment for ``n`` analysed samples every ``dt`` s.

    ``segment_s`` (s) is used as given (it must fit the record); otherwise a third of
    the record, capped so that ``omega_ship`` (rad/s; the ship's omega_theta_c) falls
    on bin ``SHIP_BIN``.
    """
    if segment_s is not None:
        nperseg = int(round(segment_s / dt))
        if nperseg < 16:
            raise ValueError(f"segment {segment_s:g} s is shorter than 16 samples of {dt:g} s")
        if nperseg > n:
            raise ValueError(f"segment {segment_s:g} s is longer than the analysed record "
                             f"({n * dt:g} s)")
        return segment_resolution(nperseg, dt, "explicit")
    record = max(16, int(n / SEGMENTS_PER_RECORD), int(MIN_SEGMENT_S / dt))
    record = min(record, n)
    if omega_ship and omega_ship > 0:
        ship = int(math.ceil(SHIP_BIN * 2 * math.pi / omega_ship / dt))
        if ship < record:
            return segment_resolution(ship, dt, "ship")
    return segment_resolution(record, dt, "record")


MIN_RECORD_SEGMENTS = 1.5
"""A segment adapted to a crossover below the band (:func:`crossover_segment`) may be up
to the analysed record over this (three 75 %-overlapped segments)."""


ADAPT_MARGIN = 1.15
"""An adapted segment must put its lowest bin at least this factor below the crossover."""


def crossover_segment(omega_c: float, n: int, dt: float) -> Resolution | None:
    """The segment for a crossover expected at ``omega_c`` rad/s: the one whose lowest bin
    lies at omega_c / CROSSOVER_MARGIN, or the longest that ``n`` analysed samples hold
    MIN_RECORD_SEGMENTS times if that is shorter and still puts the lowest bin
    ADAPT_MARGIN below omega_c; else None."""
    need = int(math.ceil(FIRST_BIN * CROSSOVER_MARGIN * 2 * math.pi / omega_c / dt))
    nperseg = min(need, int(n / MIN_RECORD_SEGMENTS))
    if nperseg < 16 or FIRST_BIN * 2 * math.pi / (nperseg * dt) > omega_c / ADAPT_MARGIN:
        return None
    return segment_resolution(nperseg, dt, "crossover")


def needed_trial_s(omega_c: float, run_in_s: float) -> float:
    """Trial length (s, run-in included, rounded up to a whole minute) whose automatic
    segment resolves a crossover at ``omega_c`` rad/s: its lowest bin at most
    omega_c / CROSSOVER_MARGIN."""
    segment = FIRST_BIN * CROSSOVER_MARGIN * 2 * math.pi / omega_c
    return 60.0 * math.ceil((run_in_s + SEGMENTS_PER_RECORD * segment) / 60.0)
