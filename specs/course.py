"""What one trial is: a frozen, fully resolved specification, and its disturbance.

A :class:`TrialSpec` holds the ship and sea state *as used* (not just their names),
so a sidecar written from ``to_dict()`` is enough to rebuild the trial on another
day even if a preset file changed. Disturbance kinds:

- ``random``: random-phase sum of sines with the ship's yaw-rate disturbance
  spectrum (4.19) in the sea state, seeded by ``seed``;
- ``multisine``: a multisine whose period is the analysed window
  (duration - run-in), on prime multiples of 1/T inside ``multisine_band``;
- ``none``: no disturbance (calm).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np

from shiphandling.sim.core import DEFAULT_DT
from shiphandling.sim.disturbance import (
    MultisineDesign,
    design_multisine,
    multisine_series,
    random_phase_series,
    yaw_disturbance_spectrum,
)
from shiphandling.sim.operator_params import McRuerParams, OperatorParams
from shiphandling.sim.sea import SeaState
from shiphandling.sim.ship import ShipParams
from shiphandling.sim.units import DEG

from .identity import SpecError, TrialIdentity
from .operators import operator_from_dict

__all__ = ["TrialSpec", "trial_disturbance", "DISTURBANCE_KINDS", "DEVICES", "INSTRUMENTS"]

DISTURBANCE_KINDS = ("random", "multisine", "none")
DEVICES = ("keyboard", "joystick", "mouse", "virtual", "external")
"""Helm devices; ``external``: an imported log's (experiments.foreign)."""
INSTRUMENTS = ("view", "compass", "heading_error", "rudder", "wheel", "rot")
"""What the course-keeping station can show: forward view with its bearing strip,
gyro-compass repeater, magnified heading-error indicator, rudder-angle indicator, helm
wheel, rate-of-turn indicator. A trial's ``instruments`` is a subset (a condition)."""


@dataclass(frozen=True)
class TrialSpec(TrialIdentity):
    """One course-keeping trial, resolved. SI units and radians, except the names ending in _deg.

    ``course_schedule`` is a tuple of (t_s, course_rad) pairs, first at t = 0.
    ``sequence`` is the trial's 1-based position in the participant's session.
    """

    study: str
    participant: str
    block: str
    sequence: int
    trial: str
    ship: ShipParams
    sea: SeaState
    duration_s: float
    run_in_s: float
    dt: float = DEFAULT_DT
    disturbance: str = "random"
    seed: int = 0
    multisine_band: tuple[float, float] = (0.01, 1.0)
    multisine_lines: str = "prime"
    course_schedule: tuple[tuple[float, float], ...] = ((0.0, 0.0),)
    rot_indicator: bool = True
    device: str = "keyboard"
    practice: bool = False
    feedback: bool = False
    rest_s: float = 0.0
    operator: OperatorParams = field(default_factory=McRuerParams)
    instruments: tuple[str, ...] = INSTRUMENTS
    kind = "course"

    def __post_init__(self):
        self.check_identity()
        if self.disturbance not in DISTURBANCE_KINDS:
            raise SpecError(f"disturbance must be one of {list(DISTURBANCE_KINDS)}, "
                            f"got {self.disturbance!r}")
        if not set(self.instruments) <= set(INSTRUMENTS):
            raise SpecError(f"instruments must be names from {list(INSTRUMENTS)}, "
                            f"got {list(self.instruments)}")

    def shows(self, instrument: str) -> bool:
        """Whether the station shows ``instrument`` (the rate of turn also needs
        ``rot_indicator``)."""
        return instrument in self.instruments and (instrument != "rot" or self.rot_indicator)

    def course_at(self, t: float) -> float:
        """Ordered course (rad) at time t (s): the last schedule entry at or before t."""
        c = self.course_schedule[0][1]
        for ts, course in self.course_schedule:
            if ts <= t + 1e-12:
                c = course
        return c

    def course_series(self, t: np.ndarray) -> np.ndarray:
        """:meth:`course_at` at every time of ``t`` (s), the same values (rad)."""
        t = np.asarray(t, float)
        out = np.full(t.shape, float(self.course_schedule[0][1]))
        for ts, course in self.course_schedule:
            out[ts <= t + 1e-12] = course
        return out

    def with_ship(self, ship: ShipParams) -> "TrialSpec":
        return replace(self, ship=ship)

    def to_dict(self) -> dict:
        d = {f: getattr(self, f) for f in self.__dataclass_fields__}
        d["ship"] = self.ship.to_dict()
        d["sea"] = self.sea.fields_dict()
        d["operator"] = self.operator.to_dict()
        d["course_schedule"] = [list(p) for p in self.course_schedule]
        d["multisine_band"] = list(self.multisine_band)
        d["instruments"] = list(self.instruments)
        d["units"] = "SI; angles in rad except *_deg"
        d["kind"] = self.kind
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "TrialSpec":
        d = dict(d)
        d.pop("units", None)
        d.pop("kind", None)
        d["ship"] = ShipParams.from_dict(d["ship"])
        d["sea"] = SeaState.from_fields(d["sea"])
        d["operator"] = operator_from_dict(d.get("operator", {"kind": "mcruer"}))
        d["course_schedule"] = tuple(tuple(float(v) for v in p) for p in d["course_schedule"])
        d["multisine_band"] = tuple(d["multisine_band"])
        if "instruments" in d:
            d["instruments"] = tuple(d["instruments"])
        return cls(**d)

    def summary(self) -> str:
        courses = ", ".join(f"{c / DEG:.0f} deg at {t:.0f} s" for t, c in self.course_schedule)
        return (f"{self.trial} ({self.block}{', practice' if self.practice else ''}): "
                f"{self.ship.name} in '{self.sea.name}', {self.duration_s:.0f} s "
                f"(run-in {self.run_in_s:.0f} s), course {courses}")


@lru_cache(maxsize=32)
def _yaw_spectrum(ship: ShipParams, sea: SeaState):
    """The yaw spectrum (4.19) of a (ship, sea), made once per process: many trials share
    it (a study's participants, a group on the batched core). Its arrays are read-only, as
    every trial gets the same object."""
    spectrum = yaw_disturbance_spectrum(ship, sea)
    for a in (spectrum.omega, spectrum.wind, spectrum.wave):
        a.setflags(write=False)
    return spectrum


def trial_disturbance(spec: TrialSpec) -> tuple[np.ndarray, MultisineDesign | None]:
    """The yaw-rate disturbance i_k (rad/s) for every step of ``spec``, and the
    multisine design when there is one. Deterministic in the spec."""
    n = spec.n_steps
    if spec.disturbance == "none" or spec.sea.calm:
        return np.zeros(n), None
    spectrum = _yaw_spectrum(spec.ship, spec.sea)
    if spec.disturbance == "random":
        rng = np.random.default_rng(spec.seed)
        return random_phase_series(spectrum, spec.duration_s, spec.dt, rng), None
    period = spec.duration_s - spec.run_in_s
    design = design_multisine(spectrum, period, spec.multisine_band, spec.multisine_lines, spec.dt)
    return multisine_series(design, spec.duration_s, spec.dt, start_s=-spec.run_in_s), design

