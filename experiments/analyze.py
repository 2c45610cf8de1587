"""Analysing logged trials: find the trial folders, read them, analyse, report,
and store the scores in each study's catalogue. A trial that cannot be read or
analysed is reported and the others go on."""

from __future__ import annotations

import multiprocessing
import os
import threading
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
from .report_cache import ReportCache, trial_stamp
from .trial_log import SIDECAR, TrialLogError, read_trial
from .workers import init_worker, stop_workers

__all__ = ["find_trials", "analyze_paths", "analyze_folder", "AnalyzeResult"]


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
    reused: int = 0


def _problem(folder: Path, exc: BaseException) -> str:
    known = isinstance(exc, (TrialLogError, ValueError, KeyError, TypeError))
    return f"{folder}: {exc}" if known else f"{folder}: {type(exc).__name__}: {exc}"


def _key_of(folder: Path) -> tuple[Path | None, str]:
    """(study folder or None, the trial's key in it: its path below the study)."""
    study = _study_of(folder)
    return study, str(folder.resolve().relative_to(study.resolve())) if study else str(folder)


def analyze_folder(folder: Path, options: AnalysisOptions):
    """(analysis, log, study folder) of one trial folder, of any kind."""
    log = read_trial(folder)
    if log.status == "running":
        raise TrialLogError(f"still being written by {holder(folder)}; analyse it when it "
                            "has ended")
    if log.unbound:                  # not attributed to anyone until it is put right
        raise TrialLogError("not analysed: " + "; ".join(p.removeprefix(f"{folder}: ")
                                                         for p in log.unbound))
    study, key = _key_of(folder)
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
    return _page_folder_of(a.key, report_dir)


def _page_folder_of(key: str, report_dir: Path) -> Path:
    return Path(report_dir) / key.replace("/", "__")


def _write_page(a, report_dir: Path) -> Path:
    return kinds.get(a.kind).report_page(a, _page_folder(a, report_dir))


def _report_page(folder: str, options: AnalysisOptions, report_dir: str) -> str:
    """Worker: re-analyse one trial (fast) and draw its page (the slow part)."""
    a, _, _ = analyze_folder(Path(folder), options)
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
                  workers: int | None = None, quiet: bool = True,
                  redraw: bool = False) -> AnalyzeResult:
    """Analyse every trial under ``paths``; scores to the catalogue; optional reports
    (trial pages drawn by ``workers`` processes, default one per core, as figures
    dominate the time). A trial that cannot be read, analysed or drawn is skipped
    with a line in ``failures``; the others go on. ``quiet=False`` draws progress bars
    (experiments.progress) for the analysis and the report pages.

    With a report, a trial whose page was drawn from the same files, options, figure
    settings and code is taken from the report's cache (experiments.report_cache):
    neither analysed nor drawn again; ``redraw`` draws every page anew. The study page
    is always drawn. ``AnalyzeResult.reused`` counts the pages kept."""
    res = AnalyzeResult()
    done = []
    folders = find_trials(paths)
    cache = ReportCache(report_dir, enabled=not redraw) if report_dir is not None else None
    reused: set[int] = set()
    stamps: dict[int, str] = {}
    problems: dict[int, list[str]] = {}
    scored = _scored_keys(folders) if catalogue and cache is not None else set()
    bar = Progress(len(folders), "trials analysed", quiet=quiet)
    for folder in folders:
        study, key = _key_of(folder)
        kept = None
        if cache is not None:
            stamps[len(done)] = stamp = trial_stamp(folder, options)
            kept = cache.load(_page_folder_of(key, report_dir), stamp)
        if kept is not None and (not catalogue or study is None or (study, key) in scored):
            a, log_problems = kept
            reused.add(len(done))
            res.analyses.append(a)
            problems[len(done)] = log_problems
            done.append(folder)
            res.flagged.extend(log_problems)
            bar.advance()
            continue
        try:
            a, log, study = analyze_folder(folder, options)
        except Exception as exc:  # one bad trial never stops the study
            res.failures.append(_problem(folder, exc))
            bar.advance(ok=False)
            stamps.pop(len(done), None)
            continue
        res.analyses.append(a)
        problems[len(done)] = list(log.problems)
        done.append(folder)
        if log.problems:
            res.flagged.extend(log.problems)
        if catalogue and study:
            _index(res, study, folder, log, a)
        bar.advance()
    bar.close()
    res.reused = len(reused)
    if catalogue:
        for study in sorted({s for s in map(_study_of, done) if s is not None}):
            study_datapackage(study)
    if report_dir is None or not res.analyses:
        return res
    report_dir = Path(report_dir)
    expected = [_page_path(a, report_dir) for a in res.analyses]
    todo = [i for i in range(len(done)) if i not in reused]
    drawn, sections = _draw_pages(res, done, todo, options, report_dir, workers, quiet, expected)
    pages = [expected[i] if i in reused else drawn.get(i) for i in range(len(done))]
    for i in todo:
        if pages[i] is not None:
            cache.store(pages[i].parent, stamps[i], res.analyses[i], problems[i])
    kept = [(a, p) for a, p in zip(res.analyses, pages) if p is not None]
    res.trial_reports = [p for _, p in kept]
    if sections is None or [p for _, p in kept] != expected:
        sections = _sections(kept, report_dir)       # drawn again for the pages there are
    res.report = write_study_page(sections, len(kept), report_dir)
    return res


def _scored_keys(folders: list[Path]) -> set[tuple[Path, str]]:
    """(study, key) of every catalogued trial with scores, in the studies of ``folders``:
    a cached trial is indexed again when its row has lost them (a rebuilt catalogue)."""
    out = set()
    for study in {s for s in map(_study_of, folders) if s is not None}:
        try:
            with Catalogue(study) as cat:
                out |= {(study, k) for k in cat.scored_keys()}
        except CatalogueError:
            continue
    return out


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


def _draw_pages(res: AnalyzeResult, done: list[Path], todo: list[int], options,
                report_dir: Path, workers: int | None, quiet: bool, expected: list[Path]):
    """The report pages of the analyses ``todo`` (indices; None where drawing failed,
    with a line in failures), and the study page's sections when a worker drew them
    alongside (None: not drawn; they assume the pages at ``expected``)."""
    workers = workers or min(len(todo) + 1, os.cpu_count() or 1)
    bar = Progress(len(todo), "report pages", quiet=quiet)
    try:
        return _draw(res, done, todo, options, report_dir, workers, bar, expected)
    finally:
        bar.close()


def can_fork_safely() -> bool:
    """Whether report workers may be forked from this process: the platform forks and no
    other thread runs here. A thread that holds a lock when the process forks leaves it
    held for ever in the child (measured: a forked page worker hung in matplotlib, its
    parent running pytest-xdist's reader thread and tqdm's monitor thread, on a machine
    whose cores were busy); then the workers are spawned and analyse their trials again."""
    return "fork" in multiprocessing.get_all_start_methods() and threading.active_count() == 1


SPAWNED_PAGES_MIN = 16
"""Spawned page workers (their own imports, each trial analysed again) pay off from about
this many pages (measured: 20 pages 14.5 s with two spawned workers against 16.2 s drawn
here; 5 pages 8.3 s against 5.5 s); fewer are drawn in this process."""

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


def _draw(res, done, todo, options, report_dir, workers, bar, expected):
    """The pages ``todo``, in ``workers`` processes when there is enough to share.

    Where the platform can fork and this process runs no other thread
    (:func:`can_fork_safely`), forked workers inherit the imports and the analyses
    already made (and start their own figures and fonts: analysis.report.plotting.
    forget_inherited_figures), and one of them draws the study page's figures alongside
    (also when a single page is new); elsewhere spawned workers re-analyse each trial
    from its folder (from SPAWNED_PAGES_MIN pages up; fewer are drawn here)."""
    pages: dict[int, Path | None] = {}

    def one(i):
        try:
            pages[i] = _write_page(res.analyses[i], report_dir)
        except Exception as exc:
            res.failures.append(_problem(done[i], exc))
            pages[i] = None
        bar.advance(pages[i] is not None)

    fork = can_fork_safely()
    shared = (len(todo) > 2 or (todo and len(done) > 2)) if fork else \
        len(todo) >= SPAWNED_PAGES_MIN
    if workers <= 1 or not shared:
        for i in todo:
            one(i)
        return pages, None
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
            futs = [pool.submit(_forked_page, i) for i in todo]
        else:
            futs = [pool.submit(_report_page, str(done[i]), options, str(report_dir))
                    for i in todo]
        for i, fut in zip(todo, futs):
            try:
                pages[i] = Path(fut.result())
            except Exception as exc:
                res.failures.append(_problem(done[i], exc))
                pages[i] = None
            bar.advance(pages[i] is not None)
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
