"""Report figures reused from page to page (analysis.report.plotting.page_figure) look
exactly like figures drawn fresh: nothing of one trial's drawing is left on the next
(notes, legends, limits), course and DP pages alike; notebooks get new figures."""
from pathlib import Path

import numpy as np
import pytest
from helpers import write_protocol
from PIL import Image

import shiphandling.analysis.report.plotting as plotting
from shiphandling.analysis.dp.figures import dp_trial_figures
from shiphandling.analysis.helmsman.figures import trial_figures
from shiphandling.analysis.helmsman.trial import AnalysisOptions
from shiphandling.experiments.analyze import analyze_folder
from shiphandling.experiments.batch import batch_specs
from shiphandling.experiments.trial_run import run_trial
from shiphandling.experiments.notes import add_note
from shiphandling.experiments.protocol import load_protocol

COURSE = """
[[block.trial]]
name = "a"
ship = "E10-10"
sea = "heavy"
duration_s = 240.0
run_in_s = 30.0
[[block.trial]]
name = "b"
ship = "A40-4"
sea = "standard"
duration_s = 120.0
run_in_s = 20.0
"""
DP = """
[[block.trial]]
name = "{name}"
kind = "dp"
allocator = "{allocator}"
sector_deg = 60.0
weather = "moderate"
duration_s = 60.0
run_in_s = 10.0
"""


def _analyses(tmp_path, text, notes=False):
    specs = batch_specs(load_protocol(write_protocol(tmp_path / "p.toml", text)), ["P001"])
    folders = [Path(run_trial(s, tmp_path / "s")["path"]) for s in specs]
    if notes:
        add_note(folders[0], "helmsman distracted", 100.0 if specs[0].kind == "course" else 30.0)
    return [analyze_folder(f, AnalysisOptions())[0] for f in folders]


def _pixels(paths: dict) -> dict:
    return {k: np.asarray(Image.open(p).convert("RGB")) for k, p in paths.items()}


@pytest.mark.parametrize("kind", ["course", "dp"])
def test_a_reused_figure_draws_what_a_fresh_one_draws(tmp_path, kind):
    if kind == "course":
        first, second = _analyses(tmp_path, COURSE, notes=True)
        draw = trial_figures
    else:
        first, second = _analyses(tmp_path, DP.format(name="q", allocator="qp")
                                  + DP.format(name="c", allocator="conventional"), notes=True)
        draw = dp_trial_figures
    plotting._PAGE_FIGURES.clear()
    fresh = _pixels(draw(second, tmp_path / "fresh"))
    draw(first, tmp_path / "first")                # notes, other limits, other legends
    reused = _pixels(draw(second, tmp_path / "reused"))
    assert len(plotting._PAGE_FIGURES) == len(fresh)  # one kept figure per page figure
    for name in fresh:
        assert fresh[name].shape == reused[name].shape, name
        assert np.array_equal(fresh[name], reused[name]), name


def test_notebooks_get_a_new_figure_every_time(tmp_path):
    a, _ = _analyses(tmp_path, COURSE)
    from shiphandling.analysis.helmsman.figures import plot_time_histories

    f1, f2 = plot_time_histories(a), plot_time_histories(a)
    assert f1 is not f2 and len(f1.axes) == len(f2.axes) == 3


def test_pages_drawn_by_forked_workers_equal_pages_drawn_here(tmp_path):
    """Forked workers draw what this process draws: no glyph corrupted by fonts shared
    with the parent (it had drawn figures before forking), no page skipped."""
    from shiphandling.experiments.analyze import analyze_paths

    specs = batch_specs(load_protocol(write_protocol(tmp_path / "p.toml", COURSE)),
                        ["P001", "P002", "P003"])
    for s in specs:
        run_trial(s, tmp_path / "s")
    here = analyze_paths([tmp_path / "s"], report_dir=tmp_path / "here", workers=1)
    forked = analyze_paths([tmp_path / "s"], report_dir=tmp_path / "forked", workers=2)
    assert not here.failures and not forked.failures
    pngs = sorted(p.relative_to(tmp_path / "here") for p in (tmp_path / "here").rglob("*.png"))
    assert len(pngs) >= 4 * len(specs)
    for rel in pngs:
        a = np.asarray(Image.open(tmp_path / "here" / rel).convert("RGB"))
        b = np.asarray(Image.open(tmp_path / "forked" / rel).convert("RGB"))
        assert a.shape == b.shape and np.array_equal(a, b), rel


def test_a_page_that_cannot_be_drawn_is_left_out_of_the_study_page(tmp_path, monkeypatch):
    """The study page is drawn alongside the trial pages, assuming all of them; when one
    fails it is drawn again without it (and the failure is reported, the rest kept)."""
    from shiphandling.experiments.analyze import analyze_paths
    from shiphandling.experiments.kinds.course.kind import CourseKind

    specs = batch_specs(load_protocol(write_protocol(tmp_path / "p.toml", COURSE)),
                        ["P001", "P002"])
    for s in specs:
        run_trial(s, tmp_path / "s")
    real = CourseKind.report_page
    broken = specs[1].key

    def report_page(self, a, folder):
        if a.key.endswith(broken):
            raise RuntimeError("no room on the disk")
        return real(self, a, folder)

    monkeypatch.setattr(CourseKind, "report_page", report_page)
    res = analyze_paths([tmp_path / "s"], report_dir=tmp_path / "r", workers=2)
    assert len(res.failures) == 1 and "no room on the disk" in res.failures[0]
    assert len(res.trial_reports) == len(specs) - 1
    page = (tmp_path / "r" / "index.html").read_text()
    assert f"{len(specs) - 1} trials" in page
    assert broken.replace("/", "__") not in page
    assert all(p.parent.name in page for p in res.trial_reports)
