"""Analysing logged trials: find the trial folders, read them, analyse, report,
and store the scores in each study's catalogue. A trial that cannot be read or
analysed is reported and the others go on."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from analysis.helmsman.trial import AnalysisOptions
from analysis.report.study_page import write_study_page

from . import kinds
from .catalogue import CATALOGUE_FILE, Catalogue
from .trial_log import SIDECAR, TrialLogError, read_trial

__all__ = ["find_trials", "analyze_paths", "AnalyzeResult"]


def find_trials(paths) -> list[Path]:
    """Trial folders named directly, or found below study folders (sorted)."""
    out = []
    for p in map(Path, paths):
        if (p / SIDECAR).exists():
            out.append(p)
        elif p.is_dir():
            found = sorted(s.parent for s in p.rglob(SIDECAR) if ".incomplete-" not in str(s.parent))
            if not found:
                raise TrialLogError(f"{p}: no trial folders (trial.json) below it")
            out.extend(found)
        else:
            raise TrialLogError(f"{p}: not a trial or study folder")
    return out


def _study_of(trial: Path) -> Path | None:
    for parent in trial.resolve().parents:
        if (parent / CATALOGUE_FILE).exists():
            return parent
    return None


@dataclass
class AnalyzeResult:
    analyses: list = field(default_factory=list)
    failures: list[str] = field(default_factory=list)
    report: Path | None = None
    trial_reports: list[Path] = field(default_factory=list)


def _analyze_folder(folder: Path, options: AnalysisOptions):
    """(analysis, sidecar, study folder) of one trial folder, of any kind."""
    log = read_trial(folder)
    study = _study_of(folder)
    key = str(folder.resolve().relative_to(study.resolve())) if study else str(folder)
    spec = kinds.spec_from_meta(log.meta)
    a = kinds.kind_of(spec).analyze(log, spec, key, options)
    a.notes[:0] = log.warnings
    return a, log.meta, study


def _write_page(a, report_dir: Path) -> Path:
    return kinds.get(a.kind).report_page(a, Path(report_dir) / a.key.replace("/", "__"))


def _report_page(folder: str, options: AnalysisOptions, report_dir: str) -> str:
    """Worker: re-analyse one trial (fast) and draw its page (the slow part)."""
    a, _, _ = _analyze_folder(Path(folder), options)
    return str(_write_page(a, Path(report_dir)))


def analyze_paths(paths, report_dir: Path | None = None,
                  options: AnalysisOptions = AnalysisOptions(), catalogue: bool = True,
                  workers: int | None = None) -> AnalyzeResult:
    """Analyse every trial under ``paths``; scores to the catalogue; optional reports
    (trial pages drawn by ``workers`` processes, default one per core, as figures
    dominate the time)."""
    res = AnalyzeResult()
    done = []
    for folder in find_trials(paths):
        try:
            a, meta, study = _analyze_folder(folder, options)
        except (TrialLogError, KeyError, ValueError) as exc:
            res.failures.append(f"{folder}: {exc}")
            continue
        res.analyses.append(a)
        done.append(folder)
        if catalogue and study:
            with Catalogue(study) as cat:
                cat.record(folder)
                cat.set_scores(meta.get("key", a.key), a.to_dict(arrays=False))
    if report_dir is None or not res.analyses:
        return res
    workers = workers or min(len(done), os.cpu_count() or 1)
    if workers > 1 and len(done) > 2:
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
            pages = pool.map(_report_page, map(str, done), [options] * len(done),
                             [str(report_dir)] * len(done))
            res.trial_reports = [Path(p) for p in pages]
    else:
        res.trial_reports = [_write_page(a, Path(report_dir)) for a in res.analyses]
    sections = []
    for kind in kinds.kinds():
        mine = [(a, p) for a, p in zip(res.analyses, res.trial_reports) if a.kind == kind.name]
        if mine:
            sections.append(kind.report_section([a for a, _ in mine], [p for _, p in mine],
                                                Path(report_dir)))
    res.report = write_study_page(sections, len(res.analyses), Path(report_dir))
    return res
