"""Analysing logged trials: find the trial folders, read them, analyse, report,
and store the scores in each study's catalogue. A trial that cannot be read or
analysed is reported and the others go on."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

from shiphandling.analysis.helmsman.trial import AnalysisOptions
from shiphandling.analysis.report.study_page import write_study_page

from . import kinds
from .attempts import is_attempt
from .catalogue import CATALOGUE_FILE, Catalogue, CatalogueError, trial_folders
from .export import study_datapackage
from .locks import holder
from .notes import read_notes
from .progress import Progress
from .trial_log import SIDECAR, TrialLogError, read_trial
from .workers import init_worker, stop_workers

__all__ = ["find_trials", "analyze_paths", "AnalyzeResult"]


def find_trials(paths) -> list[Path]:
    """Trial folders named directly, or found below study folders (sorted; earlier
    attempts moved aside are left out)."""
    out = []
    for p in map(Path, paths):
        if (p / SIDECAR).exists():
            out.append(p)
        elif p.is_dir():
            found = [f for f in trial_folders(p) if not is_attempt(f)]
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
    """What ``analyze`` did: the analyses, the trials it skipped (``failures``, one line
    each naming the folder and the problem), the ones whose rows contradict their
    sidecar (``flagged``), catalogue problems, and the report."""

    analyses: list = field(default_factory=list)
    failures: list[str] = field(default_factory=list)
    flagged: list[str] = field(default_factory=list)
    catalogue_errors: list[str] = field(default_factory=list)
    report: Path | None = None
    trial_reports: list[Path] = field(default_factory=list)


def _problem(folder: Path, exc: BaseException) -> str:
    known = isinstance(exc, (TrialLogError, ValueError, KeyError, TypeError))
    return f"{folder}: {exc}" if known else f"{folder}: {type(exc).__name__}: {exc}"


def _analyze_folder(folder: Path, options: AnalysisOptions):
    """(analysis, log, study folder) of one trial folder, of any kind."""
    log = read_trial(folder)
    if log.status == "running":
        raise TrialLogError(f"still being written by {holder(folder)}; analyse it when it "
                            "has ended")
    if log.unbound:                  # not attributed to anyone until it is put right
        raise TrialLogError("not analysed: " + "; ".join(p.removeprefix(f"{folder}: ")
                                                         for p in log.unbound))
    study = _study_of(folder)
    key = str(folder.resolve().relative_to(study.resolve())) if study else str(folder)
    try:
        spec = kinds.spec_from_meta(log.meta)
    except (ValueError, KeyError, TypeError) as exc:
        raise TrialLogError(f"{folder / SIDECAR}: the spec cannot be read ({exc})") from None
    a = kinds.kind_of(spec).analyze(log, spec, key, options)
    a.notes[:0] = log.warnings + [f"integrity: {p}" for p in log.problems]
    a.experimenter_notes = read_notes(folder)
    return a, log, study


def _page_folder(a, report_dir: Path) -> Path:
    """The folder of a trial's report page."""
    return Path(report_dir) / a.key.replace("/", "__")


def _write_page(a, report_dir: Path) -> Path:
    return kinds.get(a.kind).report_page(a, _page_folder(a, report_dir))


def _report_page(folder: str, options: AnalysisOptions, report_dir: str) -> str:
    """Worker: re-analyse one trial (fast) and draw its page (the slow part)."""
    a, _, _ = _analyze_folder(Path(folder), options)
    return str(_write_page(a, Path(report_dir)))


def _index(res: AnalyzeResult, study: Path, folder: Path, log, a) -> None:
    try:
        with Catalogue(study) as cat:
            row = cat.record(folder, log.meta, problems=log.problems)
            cat.set_scores(row["key"], a.to_dict(arrays=False))
    except (CatalogueError, TrialLogError) as exc:
        if str(exc) not in res.catalogue_errors:
            res.catalogue_errors.append(str(exc))


def analyze_paths(paths, report_dir: Path | None = None,
                  options: AnalysisOptions = AnalysisOptions(), catalogue: bool = True,
                  workers: int | None = None, quiet: bool = True) -> AnalyzeResult:
    """Analyse every trial under ``paths``; scores to the catalogue; optional reports
    (trial pages drawn by ``workers`` processes, default one per core, as figures
    dominate the time). A trial that cannot be read, analysed or drawn is skipped
    with a line in ``failures``; the others go on. ``quiet=False`` draws progress bars
    (experiments.progress) for the analysis and the report pages."""
    res = AnalyzeResult()
    done = []
    folders = find_trials(paths)
    bar = Progress(len(folders), "trials analysed", quiet=quiet)
    for folder in folders:
        try:
            a, log, study = _analyze_folder(folder, options)
        except Exception as exc:  # one bad trial never stops the study
            res.failures.append(_problem(folder, exc))
            bar.advance(ok=False)
            continue
        res.analyses.append(a)
        done.append(folder)
        if log.problems:
            res.flagged.extend(log.problems)
        if catalogue and study:
            _index(res, study, folder, log, a)
        bar.advance()
    bar.close()
    if catalogue:
        for study in sorted({s for s in map(_study_of, done) if s is not None}):
            study_datapackage(study)
    if report_dir is None or not res.analyses:
        return res
    report_dir = Path(report_dir)
    expected = [_page_path(a, report_dir) for a in res.analyses]
    pages, sections = _draw_pages(res, done, options, report_dir, workers, quiet, expected)
    kept = [(a, p) for a, p in zip(res.analyses, pages) if p is not None]
    res.trial_reports = [p for _, p in kept]
    if sections is None or [p for _, p in kept] != expected:
        sections = _sections(kept, report_dir)       # drawn again for the pages there are
    res.report = write_study_page(sections, len(kept), report_dir)
    return res


def _page_path(a, report_dir: Path) -> Path:
    """Where a trial's page is expected (every kind writes ``FOLDER/index.html``)."""
    return _page_folder(a, report_dir) / "index.html"


def _sections(kept: list, report_dir: Path) -> list[str]:
    """Each kind's HTML section of the study page, from (analysis, page) pairs."""
    sections = []
    for kind in kinds.kinds():
        mine = [(a, p) for a, p in kept if a.kind == kind.name]
        if mine:
            sections.append(kind.report_section([a for a, _ in mine], [p for _, p in mine],
                                                Path(report_dir)))
    return sections


def _draw_pages(res: AnalyzeResult, done: list[Path], options, report_dir: Path,
                workers: int | None, quiet: bool, expected: list[Path]):
    """Every trial's report page (None where drawing failed, with a line in failures),
    and the study page's sections when a worker drew them alongside (None: not drawn;
    they assume the pages at ``expected``)."""
    workers = workers or min(len(done), os.cpu_count() or 1)
    pages: list[Path | None] = []
    bar = Progress(len(done), "report pages", quiet=quiet)
    try:
        return _draw(res, done, options, report_dir, workers, pages, bar, expected)
    finally:
        bar.close()


_FORKED: tuple = ()
"""(analyses, report folder) the forked page workers draw from (inherited, not sent)."""


def _forked_worker() -> None:
    from shiphandling.analysis.report.plotting import forget_inherited_figures

    init_worker()
    forget_inherited_figures()


def _forked_page(i: int) -> str:
    analyses, report_dir = _FORKED
    return str(_write_page(analyses[i], report_dir))


def _forked_sections(expected: list[str]) -> list[str]:
    analyses, report_dir = _FORKED
    return _sections(list(zip(analyses, map(Path, expected))), report_dir)


def _draw(res, done, options, report_dir, workers, pages, bar, expected):
    """The pages, in ``workers`` processes when there are enough of them.

    Where the platform can fork, forked workers inherit the imports and the analyses
    already made (and start their own figures and fonts: analysis.report.plotting.
    forget_inherited_figures); elsewhere spawned workers re-analyse each trial from its
    folder."""
    def one(f, a):
        try:
            pages.append(_write_page(a, report_dir))
        except Exception as exc:
            res.failures.append(_problem(f, exc))
            pages.append(None)
        bar.advance(pages[-1] is not None)

    if workers <= 1 or len(done) <= 2:
        for f, a in zip(done, res.analyses):
            one(f, a)
        return pages, None
    fork = "fork" in multiprocessing.get_all_start_methods()
    global _FORKED
    if fork:
        _FORKED = (res.analyses, Path(report_dir))
        ctx, init = multiprocessing.get_context("fork"), _forked_worker
    else:
        ctx, init = multiprocessing.get_context("spawn"), init_worker
    pool = ProcessPoolExecutor(workers, mp_context=ctx, initializer=init)
    sections = None
    try:
        if fork:        # the study page's figures alongside the trial pages
            study = pool.submit(_forked_sections, [str(p) for p in expected])
            futs = [pool.submit(_forked_page, i) for i in range(len(done))]
        else:
            futs = [pool.submit(_report_page, str(f), options, str(report_dir)) for f in done]
        for f, fut in zip(done, futs):
            try:
                pages.append(Path(fut.result()))
            except Exception as exc:
                res.failures.append(_problem(f, exc))
                pages.append(None)
            bar.advance(pages[-1] is not None)
        if fork:
            try:
                sections = study.result()
            except Exception:        # drawn again here, where its error is reported
                sections = None
    except BaseException:
        stop_workers(pool)
        raise
    finally:
        _FORKED = ()
    pool.shutdown()
    return pages, sections
