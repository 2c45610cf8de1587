"""What one dynamic-positioning trial is: a frozen, fully resolved specification.

A :class:`DPTrialSpec` holds the vessel, the thruster layout (with the trial's
sector half-width applied), the allocator name and the weather *as used*, so its
``to_dict()`` in the sidecar rebuilds the trial bit for bit (exact radians are
kept next to the degrees). The wind gust and the current's variation are seeded by
``seed``; the vessel starts
at ``target + start_offset``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from shiphandling.shipdata.thruster_tables import layout_from_dict
from shiphandling.sim.core import DEFAULT_DT
from shiphandling.sim.dp.allocation import check_allocator, make_allocator
from shiphandling.sim.dp.controller import DPControllerParams
from shiphandling.sim.dp.thrusters import ThrusterLayout
from shiphandling.sim.dp.vessel import Environment, VesselParams, current_series, wind_gust_series
from shiphandling.sim.units import DEG

from .identity import TrialIdentity
from .operators import dp_operator_from_table

__all__ = ["DPTrialSpec", "DP_DEVICES", "allocator_for", "dp_gust", "dp_current"]

DP_DEVICES = ("keyboard", "joystick", "virtual")


@dataclass(frozen=True)
class DPTrialSpec(TrialIdentity):
    """One DP trial, resolved. SI units; ``target`` and ``start_offset`` are
    (north m, east m, heading rad); ``sector_deg`` is None when the layout's own
    sector half-widths are used."""

    study: str
    participant: str
    block: str
    sequence: int
    trial: str
    vessel: VesselParams
    layout: ThrusterLayout
    allocator: str
    weather: Environment
    duration_s: float
    run_in_s: float
    dt: float = DEFAULT_DT
    seed: int = 0
    sector_deg: float | None = None
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    start_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    device: str = "keyboard"
    practice: bool = False
    feedback: bool = False
    rest_s: float = 0.0
    operator: DPControllerParams = field(default_factory=DPControllerParams)
    blind: bool = True
    kind = "dp"

    def __post_init__(self):
        self.check_identity()
        check_allocator(self.allocator)

    @property
    def eta0(self) -> tuple[float, float, float]:
        return tuple(t + o for t, o in zip(self.target, self.start_offset))

    @property
    def allocator_label(self) -> str:
        """``explicit 60`` style: the allocator and its sector (none for conventional)."""
        if self.allocator == "conventional":
            return "conventional"
        widths = sorted({round(t.theta_max / DEG, 6) for t in self.layout.thrusters})
        return f"{self.allocator} {'/'.join(f'{w:g}' for w in widths)}"

    def to_dict(self) -> dict:
        d = {f: getattr(self, f) for f in self.__dataclass_fields__}
        d.update(vessel=self.vessel.to_dict(), layout=self.layout.to_dict(),
                 weather=self.weather.to_dict(), operator=self.operator.to_dict(),
                 target=list(self.target),
                 start_offset=list(self.start_offset), kind=self.kind,
                 units="SI; angles in rad except *_deg")
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "DPTrialSpec":
        d = dict(d)
        for k in ("units", "kind"):
            d.pop(k, None)
        d["vessel"] = VesselParams.from_dict(d["vessel"])
        d["layout"] = layout_from_dict(d["layout"])
        d["weather"] = Environment(**d["weather"])
        d["operator"] = dp_operator_from_table(d.get("operator", {}), "sidecar operator")
        d["target"] = tuple(float(v) for v in d["target"])
        d["start_offset"] = tuple(float(v) for v in d["start_offset"])
        return cls(**d)

    def summary(self) -> str:
        n, e, h = self.start_offset
        return (f"{self.trial} ({self.block}{', practice' if self.practice else ''}): DP of "
                f"{self.vessel.name} with {self.layout.name}, allocator {self.allocator_label}, "
                f"weather '{self.weather.name}', {self.duration_s:.0f} s (run-in "
                f"{self.run_in_s:.0f} s), start {n:g} m N, {e:g} m E, {h / DEG:g} deg off target")


@lru_cache(maxsize=32)
def allocator_for(method: str, layout: ThrusterLayout):
    """The allocator of a trial (the explicit one's regions are built once per process)."""
    return make_allocator(method, layout)


def dp_gust(spec: DPTrialSpec) -> np.ndarray:
    """The gust u_k (m/s) for every step of ``spec``; deterministic in the spec."""
    return wind_gust_series(spec.weather, spec.duration_s, spec.dt,
                            np.random.default_rng(spec.seed))


def dp_current(spec: DPTrialSpec) -> np.ndarray:
    """The current speed c_k (m/s) for every step of ``spec`` (its own stream of the seed)."""
    return current_series(spec.weather, spec.duration_s, spec.dt,
                          np.random.default_rng([spec.seed, 1]))
