"""Headless replay of a recorded DP trial: the logged force commands tau_cmd, gust and
current are fed back through the same session (the recorded allocator, or another).

The log holds tau_cmd (``X_cmd_N, Y_cmd_N, N_cmd_Nm``), the gust and the current
exactly, and the plant is deterministic, so replaying with the recorded allocator
reproduces the recorded positions, headings and thruster azimuths bit for bit on the
same machine. With another allocator the same tau sequence is re-allocated open loop
(the commands stay those the person gave in the original trial): this shows how that
allocator's thrusters would have followed them. With ``out_dir`` the replay is written
as a new trial log while it runs (once).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from shiphandling.sim.dp.allocation import check_allocator
from shiphandling.sim.units import DEG, wrap_angles, wrapped_deg
from shiphandling.specs.dp import DPTrialSpec, allocator_for

from ...recorded import Recorded, recorded_inputs
from ...trial_log import TrialLog
from .session import DPSession

__all__ = ["DPReplayResult", "replay_dp", "with_allocator", "DP_REPLAY_TOLERANCE"]

DP_REPLAY_TOLERANCE = 1e-9
"""Largest difference (m for positions, deg for angles) that ``--check`` accepts."""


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

    @property
    def checkable(self) -> str | None:
        return (None if self.same_allocator else
                "--check compares with the recorded allocator; drop --allocator/--sector")

    def to_dict(self) -> dict:
        return {"log": str(self.log), "kind": "dp", "allocator": self.allocator,
                "recorded_allocator": self.recorded_allocator, "n_samples": self.n_samples,
                "status": self.status, "max_position_diff_m": self.max_position_diff_m,
                "max_heading_diff_deg": self.max_heading_diff_deg,
                "max_azimuth_diff_deg": self.max_azimuth_diff_deg,
                "rms_position_offset_m": self.rms_position_offset_m,
                "warnings": list(self.warnings)}

    tolerance = DP_REPLAY_TOLERANCE
    tolerance_unit = "m or deg"

    @property
    def max_difference(self) -> float:
        """The largest difference ``--check`` judges (m for positions, deg for angles)."""
        return max(self.max_position_diff_m, self.max_heading_diff_deg,
                   self.max_azimuth_diff_deg)

    def reproduced(self, tol: float = DP_REPLAY_TOLERANCE) -> bool:
        return self.max_difference <= tol

    def mismatch(self) -> str:
        return (f"replayed DP trial differs from the log (position "
                f"{self.max_position_diff_m:.3g} m, heading {self.max_heading_diff_deg:.3g} deg, "
                f"azimuth {self.max_azimuth_diff_deg:.3g} deg; tolerance "
                f"{DP_REPLAY_TOLERANCE:g})")

    def check_passed(self) -> str:
        return (f"check passed: positions, headings and azimuths reproduced within "
                f"{DP_REPLAY_TOLERANCE:g}")

    def lines(self) -> list[str]:
        d = self.to_dict()
        via = "" if self.same_allocator else f" (recorded with {d['recorded_allocator']}, open loop)"
        return [f"replayed {d['n_samples']} DP samples of {d['log']} (status {d['status']}) with "
                f"allocator {d['allocator']}{via}",
                f"  rms position offset {d['rms_position_offset_m']:.3f} m; max |replayed - "
                f"recorded|: position {d['max_position_diff_m']:.3g} m, heading "
                f"{d['max_heading_diff_deg']:.3g} deg, azimuth {d['max_azimuth_diff_deg']:.3g} deg"]


def with_allocator(spec: DPTrialSpec, allocator: str | None,
                   sector_deg: float | None) -> DPTrialSpec:
    """``spec`` re-allocated with ``allocator`` and/or a sector half-width (deg): another
    trial, named ``TRIAL@explicit60`` and so on."""
    if allocator is None and sector_deg is None:
        return spec
    if allocator is not None:
        check_allocator(allocator)
    layout = spec.layout
    if sector_deg is not None:
        layout = layout.with_theta_max(sector_deg * DEG)
    new = replace(spec, allocator=allocator or spec.allocator, layout=layout,
                  sector_deg=sector_deg if sector_deg is not None else spec.sector_deg)
    allocator_for(new.allocator, new.layout)
    return replace(new, trial=f"{spec.trial}@{new.allocator_label.replace(' ', '')}")


def replay_dp(log: TrialLog, recorded_spec: DPTrialSpec, spec: DPTrialSpec,
              folder: Path | None = None) -> DPReplayResult:
    """Re-run a DP log's tau commands, gust and current through a session of ``spec``
    (the recorded spec, or one :func:`with_allocator` made); ``folder`` also writes it."""
    taus = recorded_inputs(log, ("X_cmd_N", "Y_cmd_N", "N_cmd_Nm"))
    gust = recorded_inputs(log, ("gust_mps",))[:, 0]
    current = recorded_inputs(log, ("current_mps",))[:, 0]
    f = log.frame
    n = taus.shape[0]
    raw = f[["input_x", "input_y", "input_n"]].to_numpy(float) if folder else None
    session = DPSession(spec, folder, Recorded(taus, raw),
                        helm_info={"kind": "recorded", "from": str(log.folder)},
                        extra_meta={"replay_of": str(log.folder)} if folder else None,
                        gust=gust, current=current).open()
    eta, azimuth = np.empty((n, 3)), np.empty((n, spec.layout.n))
    for k in range(n):
        eta[k] = session.step().eta
        azimuth[k] = session.last.angle
    if folder is not None:
        session.finish("complete")
    rec_az = f[[f"thr{i}_azimuth_deg" for i in range(1, spec.layout.n + 1)]].to_numpy(float)
    az_diff = np.abs(wrapped_deg(azimuth) - rec_az)
    az_diff = np.minimum(az_diff, 360.0 - az_diff)
    offset = np.hypot(eta[:, 0] - spec.target[0], eta[:, 1] - spec.target[1])
    heading_diff = np.abs(wrap_angles(eta[:, 2] - f["heading_rad"].to_numpy())) / DEG
    mx = lambda a: float(np.max(a)) if n else 0.0  # noqa: E731
    return DPReplayResult(
        Path(log.folder), spec.allocator_label, recorded_spec.allocator_label, n, log.status,
        mx(np.hypot(eta[:, 0] - f["north_m"].to_numpy(), eta[:, 1] - f["east_m"].to_numpy())),
        mx(heading_diff), mx(az_diff),
        float(np.sqrt(np.mean(offset**2))) if n else 0.0, tuple(log.warnings))
