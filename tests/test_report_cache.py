"""Reports that redraw only what changed (issue 33 item 6, experiments/report_cache.py):
after a new trial `analyze --report` draws that trial's page and the study page, and
what it writes is what a full redraw writes; anything a page is drawn from (the trial's
files, the options, the figure settings) draws it again."""
from __future__ import annotations

import filecmp
import shutil

import pytest
from helpers import run_cli, write_protocol

from shiphandling.experiments.notes import add_note
from shiphandling.experiments.report_cache import CACHE_FOLDER

TRIALS = "".join(f'[[block.trial]]\nname = "{n}"\nship = "{s}"\nsea = "heavy"\n'
                 'duration_s = 240.0\nrun_in_s = 20.0\n\n'
                 for n, s in (("a", "A10-4"), ("b", "A10-10"), ("c", "E10-10")))


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("cache")
    proto = write_protocol(tmp / "p.toml", TRIALS)
    study = tmp / "study"
    assert run_cli("batch", "--protocol", proto, "--participants", "3", "--out", study).returncode == 0
    return study


def _study(made, tmp_path):
    study = tmp_path / "study"
    shutil.copytree(made, study)
    return study


def _analyze(study, report, *extra):
    r = run_cli("analyze", study, "--report", report, *extra)
    assert r.returncode == 0, r.stderr
    return r.stdout


def _same_report(a, b):
    """The study page, its tables and figures, and every trial page's HTML, equal."""
    names = sorted(p.name for p in a.iterdir() if p.is_file())
    assert names == sorted(p.name for p in b.iterdir() if p.is_file())
    match, mismatch, errors = filecmp.cmpfiles(a, b, names, shallow=False)
    assert not mismatch and not errors, mismatch
    pages = sorted(p.relative_to(a) for p in a.glob("*/index.html"))
    assert pages == sorted(p.relative_to(b) for p in b.glob("*/index.html"))
    for page in pages:
        assert (a / page).read_bytes() == (b / page).read_bytes(), page


def _drawn(report):
    return {p.parent.name: p.stat().st_mtime_ns for p in report.glob("*/index.html")}


def test_a_new_trial_draws_its_page_and_the_study_page_as_a_full_redraw_would(made, tmp_path):
    study = _study(made, tmp_path)
    aside = tmp_path / "aside"
    late = next(study.glob("P003/03-*"))
    shutil.move(late, aside)
    report = tmp_path / "report"
    _analyze(study, report)
    before = _drawn(report)
    shutil.move(aside, late)                       # the participant's last trial comes in
    out = _analyze(study, report)
    after = _drawn(report)
    assert "(8 trial pages unchanged, 1 drawn)" in out
    assert {k for k in after if after[k] != before.get(k)} == {f"P003__{late.name}"}
    full = tmp_path / "full"
    redrawn = _analyze(study, full, "--redraw")
    assert "unchanged" not in redrawn
    assert out.replace(str(report), "R").split("report: R")[0] == \
        redrawn.replace(str(full), "R").split("report: R")[0]     # what the terminal says
    _same_report(report, full)


def test_what_a_page_is_drawn_from_draws_it_again(made, tmp_path):
    study = _study(made, tmp_path)
    report = tmp_path / "report"
    _analyze(study, report)
    assert "(9 trial pages unchanged, 0 drawn)" in _analyze(study, report)
    trial = next(study.glob("P001/02-*"))
    add_note(trial, "the volunteer sneezed", 100.0)          # an experimenter's note
    assert "(8 trial pages unchanged, 1 drawn)" in _analyze(study, report)
    assert "the volunteer sneezed" in (report / f"P001__{trial.name}" / "index.html").read_text()
    out = _analyze(study, report, "--segment-s", "200")      # another estimator setting
    assert "unchanged" not in out
    assert "unchanged" not in _analyze(study, report, "--figure-format", "svg")
    # a damaged cache entry or a deleted page is drawn again; nothing fails
    entry = next((report / CACHE_FOLDER).glob("P002__*.pickle"))
    entry.write_bytes(b"not a pickle")
    (report / f"P001__{trial.name}" / "index.html").unlink()
    out = _analyze(study, report, "--figure-format", "svg")
    assert "(7 trial pages unchanged, 2 drawn)" in out
    assert "unchanged" not in _analyze(study, report, "--figure-format", "svg", "--redraw")


def test_a_rebuilt_catalogue_gets_its_scores_back(made, tmp_path):
    """A cached page is not enough when the catalogue lost the trial's scores."""
    from shiphandling.experiments.catalogue import CATALOGUE_FILE, Catalogue

    study = _study(made, tmp_path)
    report = tmp_path / "report"
    _analyze(study, report)
    for f in study.glob(CATALOGUE_FILE + "*"):
        f.unlink()
    assert run_cli("trials", "reindex", study).returncode == 0
    out = _analyze(study, report)
    assert "unchanged" not in out
    with Catalogue(study) as cat:
        assert cat.frame()["scores_json"].notna().all()
