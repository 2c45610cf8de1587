"""Headless replay of a recorded DP trial: the logged force commands tau_cmd and wind
gust are fed back through the DP plant (the recorded allocator, or another one).

The log holds tau_cmd (``X_cmd_N, Y_cmd_N, N_cmd_Nm``), the gust and the current exactly, and the
plant is deterministic, so replaying with the recorded allocator reproduces the
recorded positions, headings and thruster azimuths bit for bit on the same machine.
With another allocator the same tau sequence is re-allocated open loop (the
commands stay those the person gave in the original trial): this shows how that
allocator's thrusters would have followed them.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from sim.allocation import ALLOCATORS, AllocationError
from sim.dp import DPPlant
from sim.ship import DEG

from .dp_session import DPSession
from .dp_spec import DPTrialSpec, allocator_for
from .replay import recorded_inputs
from .runner import trial_folder
from .trial_log import read_trial

__all__ = ["DPReplayResult", "replay_dp_trial", "RecordedTau", "DP_REPLAY_TOLERANCE"]

DP_REPLAY_TOLERANCE = 1e-9
"""Largest difference (m for positions, deg for angles) that ``--check`` accepts."""


class RecordedTau:
    """A DP commander that plays back recorded tau commands (N, N, N m), one per step."""

    def __init__(self, taus: np.ndarray, raw: np.ndarray | None = None):
        self.taus, self.raw_values, self.k = np.asarray(taus, float), raw, 0
        self.raw = None

    def command(self, obs) -> np.ndarray:
        tau = self.taus[self.k]
        if self.raw_values is not None:
            self.raw = tuple(self.raw_values[self.k])
        self.k += 1
        return tau

    def params(self) -> dict:
        return {"kind": "recorded"}


@dataclass(frozen=True)
class DPReplayResult:
    log: Path
    allocator: str
    recorded_allocator: str
    n_samples: int
    status: str
    max_position_diff_m: float
    max_heading_diff_deg: float
    max_azimuth_diff_deg: float
    rms_position_offset_m: float
    warnings: tuple[str, ...]

    @property
    def same_allocator(self) -> bool:
        return self.allocator == self.recorded_allocator

    def to_dict(self) -> dict:
        return {"log": str(self.log), "kind": "dp", "allocator": self.allocator,
                "recorded_allocator": self.recorded_allocator, "n_samples": self.n_samples,
                "status": self.status, "max_position_diff_m": self.max_position_diff_m,
                "max_heading_diff_deg": self.max_heading_diff_deg,
                "max_azimuth_diff_deg": self.max_azimuth_diff_deg,
                "rms_position_offset_m": self.rms_position_offset_m,
                "warnings": list(self.warnings)}

    def reproduced(self, tol: float = DP_REPLAY_TOLERANCE) -> bool:
        return max(self.max_position_diff_m, self.max_heading_diff_deg,
                   self.max_azimuth_diff_deg) <= tol


def _with_allocator(spec: DPTrialSpec, allocator: str | None, sector_deg: float | None):
    if allocator is None and sector_deg is None:
        return spec
    if allocator is not None and allocator not in ALLOCATORS:
        raise AllocationError(f"unknown allocator {allocator!r}; known: {', '.join(ALLOCATORS)}")
    layout = spec.layout
    if sector_deg is not None:
        if not 0 <= sector_deg <= 90:
            raise ValueError(f"--sector must be in [0, 90] deg, got {sector_deg!r}")
        layout = layout.with_theta_max(sector_deg * DEG)
    new = replace(spec, allocator=allocator or spec.allocator, layout=layout,
                  sector_deg=sector_deg if sector_deg is not None else spec.sector_deg)
    allocator_for(new.allocator, new.layout)
    # a re-allocated replay is another trial: its name (and folder) says with what
    return replace(new, trial=f"{spec.trial}@{new.allocator_label.replace(' ', '')}")


def replay_dp_trial(log_dir: Path, allocator: str | None = None, sector_deg: float | None = None,
                    out_dir: Path | None = None) -> DPReplayResult:
    """Re-run a DP log's tau commands and gust through the plant (module docstring).
    ``out_dir`` also writes the replayed trial as a new log into that study folder."""
    log = read_trial(log_dir)
    recorded_spec = DPTrialSpec.from_dict(log.meta["spec"])
    spec = _with_allocator(recorded_spec, allocator, sector_deg)
    taus = recorded_inputs(log, ("X_cmd_N", "Y_cmd_N", "N_cmd_Nm"))
    gust = recorded_inputs(log, ("gust_mps",))[:, 0]
    current = recorded_inputs(log, ("current_mps",))[:, 0]
    n = taus.shape[0]
    plant = DPPlant(spec.vessel, allocator_for(spec.allocator, spec.layout), spec.weather,
                    spec.dt, spec.eta0)
    eta, azimuth = np.empty((n, 3)), np.empty((n, spec.layout.n))
    for k in range(n):
        eta[k] = plant.vessel.eta
        act = plant.actuate(taus[k], gust[k], current[k])
        azimuth[k] = act.angle
        plant.advance(act)
    f = log.frame
    rec_az = f[[f"thr{i}_azimuth_deg" for i in range(1, spec.layout.n + 1)]].to_numpy(float)
    az_diff = np.abs(np.degrees(np.angle(np.exp(1j * azimuth))) - rec_az)
    az_diff = np.minimum(az_diff, 360.0 - az_diff)
    if out_dir is not None:
        raw = f[["input_x", "input_y", "input_n"]].to_numpy(float)
        session = DPSession(spec, trial_folder(out_dir, spec), RecordedTau(taus, raw),
                            helm_info={"kind": "recorded", "from": str(log.folder)},
                            extra_meta={"replay_of": str(log.folder)}, gust=gust,
                            current=current).open()
        while session.k < n:
            session.step()
        session.finish("complete")
    offset = np.hypot(eta[:, 0] - spec.target[0], eta[:, 1] - spec.target[1])
    heading_diff = np.abs(np.remainder(eta[:, 2] - f["heading_rad"].to_numpy() + np.pi,
                                       2 * np.pi) - np.pi) / DEG
    mx = lambda a: float(np.max(a)) if n else 0.0  # noqa: E731
    return DPReplayResult(
        Path(log_dir), spec.allocator_label, recorded_spec.allocator_label, n, log.status,
        mx(np.hypot(eta[:, 0] - f["north_m"].to_numpy(), eta[:, 1] - f["east_m"].to_numpy())),
        mx(heading_diff), mx(az_diff),
        float(np.sqrt(np.mean(offset**2))) if n else 0.0, tuple(log.warnings))
