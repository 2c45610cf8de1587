"""``study limits``: the population steers the grid of ships, locally or on Dask.

Cells (experiments.limits.runner) are cut into chunks, each run on the batched core
in one worker process (or Dask task); no per-sample logs are written, except for the
``log_sample`` cells, which also run through the ordinary trial life cycle into
``OUT/trials`` (replayable and analysable like any trial). One linear trial per ship
and sea (participant P001 unless it lost control) keeps its histories in memory and is
identified by the cross-spectral method (2.6) to check where the crossover lies.

Writes into ``OUT``: ``limits_grid.csv`` (one row per trial), ``limits_ships.csv`` (one
row per ship, sea and style), ``limits_checks.json`` and the figures of
analysis.helmsman.limits_figures.
"""

from __future__ import annotations

import json
import math
import multiprocessing
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from shiphandling.analysis.helmsman.limits_checks import check_claims
from shiphandling.analysis.report.jsonsafe import json_safe
from shiphandling.sim.core import DEFAULT_DT
from shiphandling.sim.population import LEAD_LIMIT_MEAN_DEG, population, with_style
from shiphandling.sim.sea import SeaState
from shiphandling.sim.ship import ShipParams
from shiphandling.sim.units import DEG

from ..workers import init_worker, stop_workers
from .grid import DEFAULT_L_OVER_V, DEFAULT_WIDTHS, chart_ships
from .runner import Cell, LossCriterion, cell_row, cell_spec, run_cells

__all__ = ["LimitsSpec", "LimitsResult", "build_cells", "run_limits", "history_frame", "chunk_cells", "run_chunks",
           "MAX_CHUNK"]

MAX_CHUNK = 1200
"""Cells per batched run: memory is about 2 x 8 B x steps x cells (190 MB at 10 min)."""


@dataclass(frozen=True)
class LimitsSpec:
    """What the limits study runs. ``ships`` replaces the (L/V, width) grid when given."""

    seas: tuple[SeaState, ...]
    L_over_V: tuple[float, ...] = DEFAULT_L_OVER_V
    widths_deg: tuple[float, ...] = DEFAULT_WIDTHS
    ships: tuple[ShipParams, ...] = ()
    participants: int = 8
    styles: tuple[str, ...] = ("linear", "bangbang")
    duration_s: float = 600.0
    run_in_s: float = 30.0
    dt: float = DEFAULT_DT
    seed: int = 1
    loss: LossCriterion = field(default_factory=LossCriterion)
    lead_limit_mean_deg: float = LEAD_LIMIT_MEAN_DEG
    sensitivity_lead_limits_deg: tuple[float, ...] = (20.0, 45.0)
    """Other lead-limit means the linear population is run with, to judge the claims
    resting on it (analysis.helmsman.limits_checks.judge); () runs none."""

    @property
    def grid(self) -> bool:
        return not self.ships

    def ship_list(self) -> list[ShipParams]:
        return list(self.ships) if self.ships else chart_ships(self.L_over_V, self.widths_deg)

    def to_dict(self) -> dict:
        return {"seas": [s.name for s in self.seas], "ships": [s.name for s in self.ship_list()],
                "grid": self.grid, "L_over_V_s": list(self.L_over_V),
                "widths_deg": list(self.widths_deg), "participants": self.participants,
                "styles": list(self.styles), "duration_s": self.duration_s,
                "run_in_s": self.run_in_s, "dt": self.dt, "seed": self.seed,
                "lead_limit_mean_deg": self.lead_limit_mean_deg,
                "sensitivity_lead_limits_deg": list(self.sensitivity_lead_limits_deg),
                "loss": {"lost_deg": self.loss.lost_deg, "window_s": self.loss.window_s}}


@dataclass
class LimitsResult:
    spec: LimitsSpec
    trials: pd.DataFrame
    ships: pd.DataFrame
    identified: pd.DataFrame
    logged: list[dict]
    checks: list[dict]
    figures: list[Path]


def build_cells(spec: LimitsSpec) -> list[Cell]:
    """Every trial of ``spec``: ship x sea x style x participant, in that order."""
    people = population(spec.participants, spec.seed, lead_limit_mean_deg=spec.lead_limit_mean_deg)
    return [Cell(ship, sea, p.id, p.number, with_style(p, style).traits, spec.duration_s,
                 spec.run_in_s, spec.dt, spec.seed)
            for ship in spec.ship_list() for sea in spec.seas for style in spec.styles
            for p in people]


def _identify_index(cells: list[Cell]) -> list[int]:
    """The cell per (ship, sea) whose histories are identified: the first linear one."""
    seen, out = set(), []
    for j, c in enumerate(cells):
        key = (c.ship.name, c.sea.name)
        if c.traits.style == "linear" and key not in seen:
            seen.add(key)
            out.append(j)
    return out


def run_chunk(cells: list[Cell], loss: LossCriterion, keep: tuple[int, ...]) -> tuple[list[dict], dict]:
    """Run one chunk; the rows of its cells and the identification of the kept ones."""
    result = run_cells(cells, loss, keep)
    rows = [cell_row(c, result, j) for j, c in enumerate(cells)]
    identified = {j: identify(cells[j], h) for j, h in result.histories.items()}
    return rows, identified


def history_frame(h: dict, dt: float) -> pd.DataFrame:
    """The log columns the course-keeping analysis reads, from kept histories."""
    n = h["e"].size
    return pd.DataFrame({
        "t_s": np.arange(n) * dt, "heading_error_deg": h["e"] / DEG,
        "helm_cmd_deg": h["helm"] / DEG, "helm_cmd_rad": h["helm"],
        "rudder_deg": h["rudder"] / DEG, "yaw_rate_degps": h["rate"] / DEG,
        "disturbance_degps": h["disturbance"] / DEG, "disturbance_radps": h["disturbance"]})


def identify(cell: Cell, h: dict) -> dict:
    """Crossover and lead identified by (2.6) from one kept trial."""
    from shiphandling.analysis.helmsman.trial import analyze_trial

    a = analyze_trial(history_frame(h, cell.dt), cell_spec(cell), {"status": "complete"})
    loop = a.loop
    return {"ship": cell.ship.name, "sea": cell.sea.name, "participant": cell.participant,
            "omega_theta_c_radps": a.omega_theta_c,
            "identified_crossover_radps": None if loop is None else loop.crossover_rad_s,
            "identified_lead_deg": None if loop is None else loop.helmsman_lead_deg,
            "identified_margin_deg": None if loop is None else loop.phase_margin_deg,
            "flags": list(getattr(a, "flags", []) or [])}


def chunk_cells(cells: list[Cell], workers: int) -> list[list[int]]:
    size = max(1, min(MAX_CHUNK, math.ceil(len(cells) / max(workers, 1))))
    return [list(range(i, min(i + size, len(cells)))) for i in range(0, len(cells), size)]


def run_chunks(cells, chunks, keep_of, loss, workers, scheduler, progress):
    """(rows by cell index, identification by cell index) from every chunk."""
    rows: dict[int, dict] = {}
    ident: dict[int, dict] = {}

    def take(idx, out):
        chunk_rows, chunk_ident = out
        for j, row in zip(idx, chunk_rows):
            rows[j] = row
        for local, d in chunk_ident.items():
            ident[idx[local]] = d
        if progress:
            progress.advance(n=len(idx))

    args = [([cells[j] for j in idx], loss, keep_of(idx)) for idx in chunks]
    if scheduler is not None:
        from dask.distributed import Client

        client = scheduler if isinstance(scheduler, Client) else Client(scheduler)
        try:
            futures = [client.submit(run_chunk, *a, pure=False) for a in args]
            for idx, fut in zip(chunks, futures):
                take(idx, fut.result())
        finally:
            if client is not scheduler:
                client.close()
    elif workers <= 1 or len(chunks) == 1:
        for idx, a in zip(chunks, args):
            take(idx, run_chunk(*a))
    else:
        pool = ProcessPoolExecutor(max_workers=workers, initializer=init_worker,
                                   mp_context=multiprocessing.get_context("spawn"))
        try:
            futures = {pool.submit(run_chunk, *a): idx for idx, a in zip(chunks, args)}
            for fut in as_completed(futures):
                take(futures[fut], fut.result())
        except KeyboardInterrupt:
            stop_workers(pool)
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
    return rows, ident


def summarise_ships(trials: pd.DataFrame) -> pd.DataFrame:
    """Per ship, sea and style: median and quartiles of the scores, fraction lost."""
    keys = ["ship", "sea", "style"]
    first = ["L_over_V_s", "loop_width_deg", "theta_c_deg", "required_lead_deg", "omega_theta_c_radps"]
    g = trials.groupby(keys, sort=False)
    out = g[first].first()
    for col in ("rms_heading_deg", "rms_rudder_deg"):
        out[f"{col}_median"] = g[col].median()
        out[f"{col}_q25"] = g[col].quantile(0.25)
        out[f"{col}_q75"] = g[col].quantile(0.75)
    out["lost_fraction"] = g["lost"].mean()
    out["lead_limited_fraction"] = g.apply(
        lambda d: float((d["lead_wanted_deg"] > d["lead_given_deg"] + 1e-9).mean()),
        include_groups=False)
    out["n"] = g.size()
    out = out.reset_index()
    # ships of one nominal L/V (A10-x, D10-x: 10.00 and 10.02 s) are one row of the chart
    out.insert(4, "L_over_V_group_s", [float(f"{v:.2g}") for v in out["L_over_V_s"]])
    return out


def run_limits(spec: LimitsSpec, out_dir: Path, workers: int = 1, scheduler=None,
               log_sample: int = 0, progress: bool = False) -> LimitsResult:
    """Run the study, write its tables and figures into ``out_dir``, return the tables."""
    from shiphandling.experiments.progress import Progress

    out_dir = Path(out_dir).resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    cells = build_cells(spec)
    ident_idx = set(_identify_index(cells))
    chunks = chunk_cells(cells, workers)
    keep_of = lambda idx: tuple(k for k, j in enumerate(idx) if j in ident_idx)  # noqa: E731
    bar = Progress(len(cells), "virtual trials") if progress else None
    rows, ident = run_chunks(cells, chunks, keep_of, spec.loss, workers, scheduler, bar)
    if bar:
        bar.close()
    trials = pd.DataFrame([rows[j] for j in range(len(cells))])
    ships = summarise_ships(trials)
    identified = pd.DataFrame([ident[j] for j in sorted(ident)])
    sweep = _sensitivity(spec, workers, scheduler)
    checks = check_claims(trials, ships, identified, sweep, spec.lead_limit_mean_deg,
                          _by_loss_criterion(spec, trials), spec.loss.lost_deg)
    logged = _log_sample(cells, log_sample, out_dir / "trials")
    trials.to_csv(out_dir / "limits_grid.csv", index=False)
    ships.to_csv(out_dir / "limits_ships.csv", index=False)
    identified.to_csv(out_dir / "limits_identified.csv", index=False)
    (out_dir / "limits_spec.json").write_text(json.dumps(spec.to_dict(), indent=2) + "\n")
    (out_dir / "limits_checks.json").write_text(json.dumps(json_safe(checks), indent=2) + "\n")
    figures = _figures(ships, checks, out_dir, [s.name for s in spec.seas], spec.grid)
    return LimitsResult(spec, trials, ships, identified, logged, checks, figures)


def _sensitivity(spec: LimitsSpec, workers: int, scheduler) -> dict[float, pd.DataFrame]:
    """The ship tables of linear steering at the other lead-limit means of the sweep."""
    if "linear" not in spec.styles:
        return {}
    out = {}
    for mean in spec.sensitivity_lead_limits_deg:
        if mean == spec.lead_limit_mean_deg:
            continue
        other = replace(spec, styles=("linear",), lead_limit_mean_deg=mean)
        cells = build_cells(other)
        rows, _ = run_chunks(cells, chunk_cells(cells, workers), lambda idx: (), other.loss, workers,
                           scheduler, None)
        out[mean] = summarise_ships(pd.DataFrame([rows[j] for j in range(len(cells))]))
    return out


LOSS_CRITERIA_DEG = (10.0, 20.0)
"""Other loss thresholds (running rms heading error, deg) the claims are judged by."""


def _by_loss_criterion(spec: LimitsSpec, trials: pd.DataFrame) -> dict[float, pd.DataFrame]:
    """The linear ship tables of the same trials judged lost at other thresholds: lost
    is "the largest running rms over the threshold" (analysis.helmsman.loss_of_control),
    exact from the trial's ``max_window_rms_deg``."""
    linear = trials[trials["style"] == "linear"]
    if linear.empty or not spec.sensitivity_lead_limits_deg:
        return {}
    return {x: summarise_ships(linear.assign(lost=linear["max_window_rms_deg"] > x))
            for x in LOSS_CRITERIA_DEG if x != spec.loss.lost_deg}


def _figures(ships, checks, out_dir: Path, seas: list[str], grid: bool) -> list[Path]:
    from shiphandling.analysis.helmsman.limits_figures import (
        plot_limits_chart,
        plot_limits_crossover,
        plot_limits_scores,
    )

    out = []
    for sea in seas:
        suffix = "" if len(seas) == 1 else f"-{sea}"
        out.append(plot_limits_chart(ships, out_dir / f"limits_chart{suffix}.png", sea, grid))
        out.append(plot_limits_scores(ships, out_dir / f"limits_scores{suffix}.png", sea))
    cross = next((c for c in checks if c["figure"] == "limits_crossover.png"), None)
    if cross is not None:
        out.append(plot_limits_crossover(cross["evidence"]["trials"], out_dir / "limits_crossover.png"))
    return out


def sample_indices(n_cells: int, n: int) -> list[int]:
    """``n`` cells spread evenly over the study (the first, then every n_cells/n-th)."""
    if n <= 0:
        return []
    n = min(n, n_cells)
    return sorted({int(k * n_cells / n) for k in range(n)})


def _log_sample(cells: list[Cell], n: int, folder: Path) -> list[dict]:
    from shiphandling.experiments.trial_run import run_trial

    out = []
    for j in sample_indices(len(cells), n):
        r = run_trial(cell_spec(cells[j]), folder)
        out.append({"cell": j, "key": r.get("key"), "status": r.get("status"),
                    "path": r.get("path")})
    return out
