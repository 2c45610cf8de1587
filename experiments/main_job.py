"""The main job (``main.py run`` without a display, ``make run``): the default study's
trials for virtual helmsmen, simulated into a study folder and, when every trial
completed, analysed with its report (experiments.analyze.analyze_paths). The command
prints; this module decides what runs and in which order."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .analyze import analyze_paths
from .batch import batch_specs, simulate_specs
from .protocol import DEFAULT_PROTOCOL, load_protocol

__all__ = ["MainJob", "default_people", "run_main_job"]


@dataclass
class MainJob:
    """The job's participants, their specs, one result row per spec (in spec order) and
    the analysis (None when a trial did not complete, so nothing was analysed)."""

    people: list[str]
    specs: list
    trials: list[dict]
    analysis: object | None = None

    @property
    def complete(self) -> bool:
        return all(r["status"] == "complete" for r in self.trials)

    @property
    def exit_code(self) -> int:
        """1 when a trial did not complete, or the analysis skipped or flagged one."""
        if not self.complete:
            return 1
        a = self.analysis
        return 1 if a is not None and (a.failures or a.flagged) else 0


def default_people(participant: str | None, n: int) -> list[str]:
    """The one participant asked for, or ``virtual-1`` ... ``virtual-N``."""
    return [participant] if participant else [f"virtual-{k}" for k in range(1, n + 1)]


def run_main_job(out, people: list[str], operator_table: dict | None = None,
                 rerun_changed: bool = False, wait_s: float = 0.0, on_result=None,
                 after_simulation=None, options=None, quiet: bool = False) -> MainJob:
    """Simulate the default protocol for ``people`` into ``out`` (``on_result(spec, row)``
    as each trial ends), call ``after_simulation(job)``, then analyse ``out`` with its
    report in ``out/report`` when every trial completed."""
    from shiphandling.analysis.helmsman.trial import AnalysisOptions

    specs = batch_specs(load_protocol(DEFAULT_PROTOCOL()), people, operator_table)
    trials = simulate_specs(specs, out, rerun_changed, wait_s,
                            on_result=None if on_result is None else
                            (lambda i, r: on_result(specs[i], r)))
    job = MainJob(people, specs, trials)
    if after_simulation is not None:
        after_simulation(job)
    if job.complete:
        job.analysis = analyze_paths([out], report_dir=str(Path(out) / "report"),
                                     options=options or AnalysisOptions(), quiet=quiet)
    return job
