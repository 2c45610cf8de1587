"""Headless replay of a recorded trial: the logged helm commands and disturbance are
fed back through the simulation core (optionally on another ship).

Because the log holds the exact SI inputs (``helm_cmd_rad``, ``disturbance_radps``,
written with ``repr``) and the core is deterministic, replaying on the recorded ship
reproduces the recorded headings bit for bit on the same machine.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.core import Simulation
from sim.ship import DEG, ShipParams

from .runner import TrialSession, trial_folder
from .trial_log import TrialLog, TrialLogError, read_trial
from .trial_spec import TrialSpec

__all__ = ["ReplayResult", "replay_trial", "RecordedHelm", "REPLAY_TOLERANCE_DEG",
           "recorded_inputs"]

REPLAY_TOLERANCE_DEG = 1e-9


class RecordedHelm:
    """A helm that plays back recorded commands (rad), one per step."""

    def __init__(self, commands: np.ndarray, raw: np.ndarray | None = None):
        self.commands = np.asarray(commands, float)
        self.raw_values = raw
        self.k = 0
        self.raw = float("nan")

    def command(self, obs) -> float:
        cmd = float(self.commands[self.k])
        if self.raw_values is not None:
            self.raw = float(self.raw_values[self.k])
        self.k += 1
        return cmd

    def params(self) -> dict:
        return {"kind": "recorded"}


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

    @property
    def max_abs_diff_deg(self) -> float:
        if self.n_samples == 0:
            return 0.0
        return float(np.max(np.abs(self.heading_deg - self.recorded_heading_deg)))

    def to_dict(self) -> dict:
        return {"log": str(self.log), "ship": self.ship, "recorded_ship": self.recorded_ship,
                "n_samples": self.n_samples, "status": self.status,
                "max_abs_diff_deg": self.max_abs_diff_deg,
                "rms_heading_deg": float(np.sqrt(np.mean(self.heading_deg**2)))
                if self.n_samples else None,
                "warnings": list(self.warnings)}


def recorded_inputs(log: TrialLog, names) -> np.ndarray:
    """The columns ``names`` of a log as an (n, len(names)) array; TrialLogError naming
    the line if any is not a number (such a log cannot be replayed)."""
    arr = log.frame[list(names)].to_numpy(float)
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        raise TrialLogError(f"{log.folder}: line {int(np.flatnonzero(bad)[0]) + 2}: "
                            f"{' or '.join(names)} is not a number; cannot replay")
    return arr


def replay_trial(log_dir: Path, ship: ShipParams | None = None,
                 out_dir: Path | None = None) -> ReplayResult:
    """Re-run a log's helm commands and disturbance through the core.

    ``ship`` replays the same input on another ship. ``out_dir`` also writes the
    replayed trial as a new log there (a study folder).
    """
    log = read_trial(log_dir)
    spec = TrialSpec.from_dict(log.meta["spec"])
    use = ship or spec.ship
    cmd, dist = recorded_inputs(log, ("helm_cmd_rad", "disturbance_radps")).T
    recorded = log.frame["heading_rad"].to_numpy()
    sim = Simulation(use, spec.dt, psi0=float(recorded[0]) if recorded.size else 0.0)
    psi = np.empty(cmd.size)
    for k in range(cmd.size):
        psi[k] = sim.state.psi
        sim.step(cmd[k], dist[k])
    if out_dir is not None:
        new = spec.with_ship(use)
        session = TrialSession(new, trial_folder(out_dir, new), RecordedHelm(cmd),
                               helm_info={"kind": "recorded", "from": str(log.folder)},
                               extra_meta={"replay_of": str(log.folder)}, disturbance=dist).open()
        while session.k < cmd.size:
            session.step()
        session.finish("complete")
    return ReplayResult(Path(log_dir), use.name, spec.ship.name, int(cmd.size), log.status,
                        psi / DEG, recorded / DEG, tuple(log.warnings))
