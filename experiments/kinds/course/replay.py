"""Headless replay of a recorded course-keeping trial: the logged helm commands and
disturbance are fed back through the same session (optionally on another ship).

Because the log holds the exact SI inputs (``helm_cmd_rad``, ``disturbance_radps``,
written with ``repr``) and the core is deterministic, replaying on the recorded ship
reproduces the recorded headings bit for bit on the same machine. With ``out_dir``
the replay is written as a new trial log while it runs (once).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shiphandling.sim.ship import ShipParams
from shiphandling.sim.units import DEG
from shiphandling.specs.course import TrialSpec

from ...recorded import Recorded, recorded_inputs
from ...trial_log import TrialLog
from .session import CourseSession

__all__ = ["ReplayResult", "replay_course", "REPLAY_TOLERANCE_DEG"]

REPLAY_TOLERANCE_DEG = 1e-9


@dataclass(frozen=True)
class ReplayResult:
    log: Path
    ship: str
    recorded_ship: str
    n_samples: int
    status: str
    heading_deg: np.ndarray
    recorded_heading_deg: np.ndarray
    warnings: tuple[str, ...]
    external: str | None = None
    """The source of a log imported from elsewhere (operator kind ``external``), else None."""

    @property
    def max_abs_diff_deg(self) -> float:
        if self.n_samples == 0:
            return 0.0
        return float(np.max(np.abs(self.heading_deg - self.recorded_heading_deg)))

    @property
    def checkable(self) -> str | None:
        """Why ``--check`` cannot apply (None if it can)."""
        if self.external is not None:
            return (f"{self.log}: imported from outside this simulator ("
                    f"{self.external or 'operator kind external'}): --check compares a replay "
                    "with a log this simulator wrote, and this log's headings come from "
                    "another one; replay without --check re-runs its recorded helm and "
                    "disturbance through this simulator's ship")
        return (None if self.ship == self.recorded_ship
                else "--check compares with the recorded ship; drop --ship")

    tolerance = REPLAY_TOLERANCE_DEG
    tolerance_unit = "deg"

    @property
    def max_difference(self) -> float:
        """The largest difference ``--check`` judges (deg)."""
        return self.max_abs_diff_deg

    def reproduced(self) -> bool:
        return self.max_abs_diff_deg <= REPLAY_TOLERANCE_DEG

    def mismatch(self) -> str:
        return (f"replayed headings differ by {self.max_abs_diff_deg:.3g} deg "
                f"(> {REPLAY_TOLERANCE_DEG:g} deg)")

    def check_passed(self) -> str:
        return f"check passed: headings reproduced within {REPLAY_TOLERANCE_DEG:g} deg"

    def to_dict(self) -> dict:
        """The replay's summary; ``rms_heading_angle_deg`` is the rms of the replayed
        heading angle (not the heading error a trial's scores give), and
        ``rms_heading_deg`` the same value under its name before the two were told apart."""
        rms_angle = (float(np.sqrt(np.mean(self.heading_deg**2))) if self.n_samples
                     else None)
        return {"log": str(self.log), "ship": self.ship, "recorded_ship": self.recorded_ship,
                "n_samples": self.n_samples, "status": self.status,
                "max_abs_diff_deg": self.max_abs_diff_deg,
                "open_loop": self.ship != self.recorded_ship,
                "rms_heading_angle_deg": rms_angle, "rms_heading_deg": rms_angle,
                "warnings": list(self.warnings)}

    def lines(self) -> list[str]:
        d = self.to_dict()
        on = "" if self.ship == self.recorded_ship else (f" (recorded on {self.recorded_ship}; open loop: the "
                                                           "recorded helm, which does not react to these "
                                                           "headings; replay --model for a closed-loop model)")
        rms = "-" if d["rms_heading_angle_deg"] is None else f"{d['rms_heading_angle_deg']:.4f}"
        return [f"replayed {d['n_samples']} samples of {d['log']} (status {d['status']}) on "
                f"{d['ship']}{on}",
                f"  rms heading angle {rms} deg; max |replayed - recorded "
                f"heading| = {d['max_abs_diff_deg']:.3g} deg"]


def replay_course(log: TrialLog, spec: TrialSpec, folder: Path | None = None,
                  ship: ShipParams | None = None) -> ReplayResult:
    """Re-run a log's helm commands and disturbance through a session of ``spec``
    (on ``ship`` if given); ``folder`` also writes the replay there as a trial log."""
    use = ship or spec.ship
    cmd, dist = recorded_inputs(log, ("helm_cmd_rad", "disturbance_radps")).T
    recorded = log.frame["heading_rad"].to_numpy()
    session = CourseSession(spec.with_ship(use), folder, Recorded(cmd),
                            helm_info={"kind": "recorded", "from": str(log.folder)},
                            extra_meta={"replay_of": str(log.folder)} if folder else None,
                            disturbance=dist).open()
    psi = np.empty(cmd.size)
    for k in range(cmd.size):
        psi[k] = session.step().heading
    if folder is not None:
        session.finish("complete")
    external = spec.operator.source if spec.operator.kind == "external" else None
    return ReplayResult(Path(log.folder), use.name, spec.ship.name, int(cmd.size), log.status,
                        psi / DEG, recorded / DEG, tuple(log.warnings), external)
