"""A toy kind of trial, registered from outside the project's packages: a free run with
the rudder held at a fixed angle (the start of a spiral test). It proves that a kind is
one module: it is registered through ``SHIPHANDLING_KINDS=toy_kind`` and then runs
through ``simulate``, ``replay --check``, ``analyze`` and ``trials list`` with no other
module knowing it.

Analysis: the steady yaw rate at the end of the run, against the steady turn of
(AII.1), r + alpha r^3 = K delta (the root on the branch the ship settles on).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from shiphandling.experiments import kinds
from shiphandling.experiments.checks import ProtocolError, number
from shiphandling.experiments.recorded import Recorded, recorded_inputs
from shiphandling.experiments.session import LoggedSession
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.core import DEFAULT_DT, Simulation
from shiphandling.sim.ship import ShipParams
from shiphandling.sim.units import DEG
from shiphandling.specs.identity import TrialIdentity

COLUMNS = ("t_s", "heading_deg", "yaw_rate_degps", "rudder_deg", "event", "heading_rad",
           "helm_cmd_rad")


@dataclass(frozen=True)
class FreeRunSpec(TrialIdentity):
    study: str
    participant: str
    block: str
    sequence: int
    trial: str
    ship: ShipParams
    rudder_rad: float
    duration_s: float
    run_in_s: float
    dt: float = DEFAULT_DT
    seed: int = 0
    device: str = "virtual"
    practice: bool = False
    feedback: bool = False
    rest_s: float = 0.0
    extra: dict = field(default_factory=dict)
    kind = "freerun"

    def __post_init__(self):
        self.check_identity()

    def to_dict(self) -> dict:
        d = {f: getattr(self, f) for f in self.__dataclass_fields__}
        return dict(d, ship=self.ship.to_dict(), kind=self.kind)

    @classmethod
    def from_dict(cls, d: dict) -> "FreeRunSpec":
        d = {k: v for k, v in d.items() if k != "kind"}
        return cls(**dict(d, ship=ShipParams.from_dict(d["ship"])))

    def summary(self) -> str:
        return f"{self.trial}: free run of {self.ship.name} at {self.rudder_rad / DEG:g} deg rudder"


class FixedRudder:
    def __init__(self, rudder):
        self.rudder, self.raw = rudder, math.nan

    def command(self, obs):
        return self.rudder

    def params(self):
        return {"kind": "fixed_rudder", "rudder_rad": self.rudder}


class FreeRunSession(LoggedSession):
    def __init__(self, spec, folder, helm, helm_info=None, extra_meta=None):
        self.sim = Simulation(spec.ship, spec.dt)
        super().__init__(spec, folder, helm, helm_info, extra_meta, COLUMNS)

    def step(self, wall_s=math.nan):
        s = self.sim.state
        obs = {"t": self.k * self.spec.dt, "heading": s.psi, "rate": s.r, "rudder": s.delta}
        cmd = float(self.helm.command(obs))
        self._log((obs["t"], s.psi / DEG, s.r / DEG, s.delta / DEG, "", s.psi, cmd))
        self.k += 1
        self.sim.step(cmd, 0.0)
        return obs


@dataclass
class FreeRunReplay:
    log: Path
    max_abs_diff_deg: float
    checkable = None
    tolerance = 1e-9
    tolerance_unit = "deg"

    @property
    def max_difference(self):
        return self.max_abs_diff_deg

    def reproduced(self):
        return self.max_abs_diff_deg <= 1e-9

    def mismatch(self):
        return f"free-run headings differ by {self.max_abs_diff_deg:g} deg"

    def check_passed(self):
        return "check passed: free run reproduced"

    def to_dict(self):
        return {"log": str(self.log), "max_abs_diff_deg": self.max_abs_diff_deg, "warnings": []}

    def lines(self):
        return [f"replayed free run {self.log}: max diff {self.max_abs_diff_deg:g} deg"]


@dataclass
class FreeRunAnalysis:
    key: str
    steady_rate_degps: float
    predicted_rate_degps: float
    notes: list
    kind = "freerun"

    def to_dict(self, arrays: bool = True):
        return {"key": self.key, "steady_rate_degps": self.steady_rate_degps,
                "predicted_rate_degps": self.predicted_rate_degps, "notes": self.notes}


def steady_turn_rates(ship: ShipParams, rudder: float) -> np.ndarray:
    """Real roots r of r + alpha r^3 = K delta (AII.1, steady turn), rad/s."""
    roots = np.roots([ship.alpha, 0.0, 1.0, -ship.K * rudder]) if ship.alpha else \
        np.array([ship.K * rudder])
    return np.sort(roots[np.abs(roots.imag) < 1e-12].real)


class FreeRunKind(kinds.TrialKind):
    name = "freerun"
    label = "free-run"
    spec_type = FreeRunSpec
    protocol_keys = frozenset({"ship", "rudder_deg", "duration_s", "run_in_s", "seed",
                               "device", "feedback"})
    protocol_defaults = {"rudder_deg": 10.0, "duration_s": 300.0, "run_in_s": 0.0,
                         "device": "virtual", "feedback": False}
    score_columns = ("steady_rate_degps",)
    list_columns = ("steady_rate_degps",)
    example_trial = {"name": "spiral", "ship": "A10-10", "rudder_deg": 10.0, "duration_s": 120.0}

    def check_trial(self, where, t, base):
        if "ship" not in t:
            raise ProtocolError(f"{where}: missing key 'ship'")
        number(where, "rudder_deg", t["rudder_deg"])
        return kinds.CheckedTrial(t, load_ship(t["ship"]))

    def build_spec(self, ctx):
        return FreeRunSpec(**ctx.common(), ship=ctx.resolved,
                           rudder_rad=float(ctx.table["rudder_deg"]) * DEG)

    def columns(self, spec):
        return COLUMNS

    def virtual_operator(self, spec):
        return FixedRudder(spec.rudder_rad)

    def session(self, spec, folder, helm, helm_info=None, extra_meta=None, inputs=None):
        return FreeRunSession(spec, folder, helm, helm_info, extra_meta)

    def error_sample(self, obs):
        return obs["rate"] / DEG

    def replay(self, log, spec, out_dir=None):
        cmd = recorded_inputs(log, ("helm_cmd_rad",))[:, 0]
        session = FreeRunSession(spec, None, Recorded(cmd))
        psi = np.array([session.step()["heading"] for _ in range(cmd.size)])
        diff = float(np.max(np.abs(psi - log.frame["heading_rad"].to_numpy()))) / DEG
        return FreeRunReplay(Path(log.folder), diff)

    def analyze(self, log, spec, key, options):
        f = log.frame
        steady = float(f["yaw_rate_degps"].iloc[-200:].mean())
        roots = steady_turn_rates(spec.ship, spec.rudder_rad) / DEG
        predicted = float(roots[np.argmin(np.abs(roots - steady))])
        return FreeRunAnalysis(key, steady, predicted, [])

    def describe(self, d):
        return (f"{d['key']}: free run, steady yaw rate {d['steady_rate_degps']:.4f} deg/s "
                f"(steady turn of (AII.1): {d['predicted_rate_degps']:.4f} deg/s)")

    def report_page(self, analysis, folder):
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / "index.html"
        path.write_text(f"<html><body>{self.describe(analysis.to_dict())}</body></html>")
        return path

    def report_section(self, analyses, pages, folder):
        return f"<h2>free runs ({len(analyses)})</h2>"

    def catalogue_fields(self, spec):
        return {"ship": spec.ship.name, "sea": "calm"}


kinds.register(FreeRunKind())
