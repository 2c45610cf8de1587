"""Virtual trials of the limits study, many at once on the batched core.

A *cell* is one trial: a ship, a sea state, a participant and a steering style. Its
random inputs are those of the course-keeping trial the life cycle would run for the
same spec (:func:`cell_spec`): the yaw-rate disturbance from
``default_rng(trial_seed)`` (specs.course.trial_disturbance) and the remnant from
``default_rng([trial_seed, participant number, HELMSMAN_SEED_TAG])``. The batched
core (sim.core.BatchSimulation) and the batched helmsmen (sim.human_operators) do
the same arithmetic as the per-trial path, so a cell equals its logged trial to the bit
(tests/test_limits_study.py).

Per cell, after the run-in: rms heading error and rudder (deg), the largest
``window_s`` running rms of the heading error, and ``lost``: control is lost when that
running rms exceeds ``lost_deg`` (defaults 60 s and 15 deg; stated in docs/limits.md).
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass

import numpy as np

from shiphandling.analysis.helmsman.loss_of_control import LossCriterion, loss_of_control
from shiphandling.experiments.kinds.course.kind import HELMSMAN_SEED_TAG
from shiphandling.sim.core import BatchSimulation
from shiphandling.sim.disturbance import random_phase_series, yaw_disturbance_spectrum
from shiphandling.sim.human_operators import HumanHelmsmen, HumanTraits, adapt, wrap_errors
from shiphandling.sim.sea import SeaState
from shiphandling.sim.ship import ShipParams, loop_width
from shiphandling.sim.units import DEG
from shiphandling.specs.course import TrialSpec

__all__ = ["Cell", "LossCriterion", "trial_seed", "cell_spec", "run_cells", "CellResult"]

_D = 180.0 / math.pi


@dataclass(frozen=True)
class Cell:
    """One virtual trial of the grid."""

    ship: ShipParams
    sea: SeaState
    participant: str
    number: int
    traits: HumanTraits
    duration_s: float
    run_in_s: float
    dt: float
    seed: int                  # the study seed

    @property
    def trial_seed(self) -> int:
        return trial_seed(self.seed, self.ship.name, self.sea.name, self.number)


def trial_seed(seed: int, ship: str, sea: str, number: int) -> int:
    """The disturbance seed of one cell: CRC-32 of ``seed|ship|sea|number`` (stable
    across machines and Python versions)."""
    return zlib.crc32(f"{seed}|{ship}|{sea}|{number}".encode())


def cell_spec(cell: Cell, study: str = "limits") -> TrialSpec:
    """The course-keeping trial spec of ``cell``: what ``simulate`` would run and log."""
    return TrialSpec(study=study, participant=cell.participant, block=cell.traits.style,
                     sequence=1, trial=f"{cell.ship.name}-{cell.sea.name}", ship=cell.ship,
                     sea=cell.sea, duration_s=cell.duration_s, run_in_s=cell.run_in_s, dt=cell.dt,
                     disturbance="random", seed=cell.trial_seed, operator=cell.traits,
                     device="virtual")


@dataclass
class CellResult:
    """Scores of the cells of one run, arrays over cells, and the histories of the
    cells asked for (rad, rad/s; rows are steps)."""

    rms_heading_deg: np.ndarray
    rms_rudder_deg: np.ndarray
    max_window_rms_deg: np.ndarray
    lost: np.ndarray
    time_to_loss_s: np.ndarray
    histories: dict[int, dict[str, np.ndarray]]
    laws: list          # the steering law each cell's helmsman settled on (Adapted)


def _disturbances(cells: list[Cell]) -> np.ndarray:
    """(n_steps, n_cells), contiguous rows: the disturbance of every cell at step k."""
    n_steps = int(round(cells[0].duration_s / cells[0].dt))
    out = np.zeros((n_steps, len(cells)))
    spectra: dict[tuple[str, str], object] = {}
    for j, c in enumerate(cells):
        if c.sea.calm:
            continue
        key = (c.ship.name, c.sea.name)
        if key not in spectra:
            spectra[key] = yaw_disturbance_spectrum(c.ship, c.sea)
        out[:, j] = random_phase_series(spectra[key], c.duration_s, c.dt,
                                        np.random.default_rng(c.trial_seed))
    return out


def run_cells(cells: list[Cell], loss: LossCriterion = LossCriterion(),
              keep: tuple[int, ...] = ()) -> CellResult:
    """Run ``cells`` together (same dt and duration) and score them; ``keep`` lists the
    cell indices whose histories (heading error e, helm delta*, disturbance i, heading
    psi, rudder delta, indicated rate r + i) are returned."""
    if not cells:
        raise ValueError("no cells to run")
    dt, duration = cells[0].dt, cells[0].duration_s
    if any(c.dt != dt or c.duration_s != duration for c in cells):
        raise ValueError("cells run together must share dt and duration")
    n = len(cells)
    n_steps = int(round(duration / dt))
    dist = _disturbances(cells)
    laws = [adapt(c.traits, c.ship, dt) for c in cells]
    helm = HumanHelmsmen(laws)
    helm.reset([np.random.default_rng([c.trial_seed, c.number, HELMSMAN_SEED_TAG]) for c in cells])
    sim = BatchSimulation([c.ship for c in cells], dt=dt, psi0=0.0)
    err = np.empty((n_steps, n))
    rud = np.empty((n_steps, n))
    keep = tuple(keep)
    kept = {j: {name: np.empty(n_steps) for name in ("e", "helm", "psi", "rudder", "rate")}
            for j in keep}
    course = np.zeros(n)
    for k in range(n_steps):
        st = sim.state
        i = dist[k]
        e = wrap_errors(course, st.psi)
        rate = st.r + i
        cmd = helm.command(e, rate)
        err[k] = e
        rud[k] = st.delta
        for j, h in kept.items():
            h["e"][k], h["helm"][k], h["psi"][k] = e[j], cmd[j], st.psi[j]
            h["rudder"][k], h["rate"][k] = st.delta[j], rate[j]
        sim.step(cmd, i)
    first = int(math.ceil(cells[0].run_in_s / dt - 1e-9))
    e_deg, r_deg = err[first:] * _D, rud[first:] * _D
    rms_e = np.sqrt(np.mean(e_deg**2, axis=0))
    rms_r = np.sqrt(np.mean(r_deg**2, axis=0))
    lost, t_loss, max_window = loss_of_control(e_deg, dt, loss, first)
    for j in keep:
        kept[j]["disturbance"] = dist[:, j].copy()
    return CellResult(rms_e, rms_r, max_window, lost, t_loss, kept, laws)


def cell_row(cell: Cell, result: CellResult, j: int) -> dict:
    """One row of the grid CSV for cell ``j`` of ``result``."""
    law = result.laws[j]
    return {
        "ship": cell.ship.name, "L_over_V_s": cell.ship.L_over_V,
        "loop_width_deg": loop_width(cell.ship.K, cell.ship.alpha) / DEG, "sea": cell.sea.name,
        "participant": cell.participant, "style": cell.traits.style,
        "theta_c_deg": law.theta_c / DEG, "required_lead_deg": -law.theta_c / DEG,
        "omega_theta_c_radps": law.omega_theta_c, "omega_c_radps": law.omega_c,
        "lead_given_deg": law.lead_rad / DEG, "lead_wanted_deg": law.lead_wanted_rad / DEG,
        "lead_max_deg": cell.traits.lead_max_rad / DEG, "tau_s": cell.traits.tau_s,
        "rms_heading_deg": float(result.rms_heading_deg[j]),
        "rms_rudder_deg": float(result.rms_rudder_deg[j]),
        "max_window_rms_deg": float(result.max_window_rms_deg[j]),
        "lost": bool(result.lost[j]), "time_to_loss_s": float(result.time_to_loss_s[j]),
        "trial_seed": cell.trial_seed,
    }
