"""Figures fit for a paper (issue 18 item 7): the report in SVG at a chosen dpi, no
noise bars, integer ticks for counts, the printed minimum marked, spectra limited to the
decades that carry the signal."""

from __future__ import annotations

import numpy as np
import pandas as pd
from helpers import run_cli

from shiphandling.analysis.autopilot.plots import plot_power_loss_map
from shiphandling.analysis.autopilot.studies import AutopilotCondition, power_loss_map
from shiphandling.analysis.dp.figures import plot_allocator_comparison
from shiphandling.analysis.helmsman.figures import plot_learning_curves, plot_spectra
from shiphandling.analysis.helmsman.trial import analyze_trial
from shiphandling.experiments.adhoc import single_trial_spec
from shiphandling.experiments.trial_run import run_trial
from shiphandling.experiments.trial_log import read_trial
from shiphandling.shipdata.seas import load_sea
from shiphandling.shipdata.ships import load_ship


def test_report_in_svg_at_a_chosen_dpi(tmp_path):
    r = run_cli("simulate", "--ship", "A10-4", "--sea", "heavy", "--duration", "120",
                "--out", str(tmp_path / "s"), "--json")
    assert r.returncode == 0
    rep = tmp_path / "rep"
    out = run_cli("analyze", str(tmp_path / "s"), "--report", str(rep), "--figure-format", "svg",
                  "--dpi", "150")
    assert out.returncode == 0, out.stderr
    page = next(rep.glob("*/index.html"))
    assert sorted(p.suffix for p in page.parent.iterdir() if p.name != "index.html") == [".svg"] * 4
    assert ".png" not in page.read_text() and ".svg'" in (rep / "index.html").read_text()
    bad = run_cli("analyze", str(tmp_path / "s"), "--report", str(rep), "--dpi", "5")
    assert bad.returncode == 2 and "--dpi" in bad.stderr


def test_floating_point_noise_is_drawn_as_zero_not_as_bars():
    rows = []
    for alloc in ("conventional", "explicit 60"):
        row = {"allocator": alloc, "weather": "moderate"}
        for m in ("rms_position_m", "rms_heading_deg", "thrust_cost", "slew_limit_s",
                  "azimuth_reversals"):
            row[f"{m}_mean"], row[f"{m}_sd"] = 1.0, 0.1
        row["rms_force_error_N_mean"], row["rms_force_error_N_sd"] = 1e-11, 1e-12
        rows.append(row)
    fig = plot_allocator_comparison(pd.DataFrame(rows))
    force = [ax for ax in fig.axes if "force error" in ax.get_title()][0]
    assert [p.get_height() for p in force.patches] == [0.0, 0.0]
    assert force.get_ylim() == (-1.0, 1.0)


def test_counts_have_integer_ticks_and_the_minimum_is_marked():
    curves = pd.DataFrame({"P001": [1.0, 0.9, 0.8]}, index=[1, 2, 3])
    ax = plot_learning_curves(curves).axes[0]
    ticks = [t for t in ax.get_xticks() if 1 <= t <= 3]
    assert ticks and all(float(t).is_integer() for t in ticks)
    cond = AutopilotCondition.build(load_ship("E10-10"), load_sea("standard"), n_omega=400)
    m = power_loss_map(cond, 3.0, 60.0, 25)
    fig = plot_power_loss_map(m.power_loss, m.margins, cond.ship, None, cond.title)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any(lab.startswith(f"minimum J {m.minimum['J_percent']:.3f} %") for lab in labels)


def test_spectra_show_six_decades_below_the_peak(tmp_path):
    spec = single_trial_spec("A10-10", "heavy", 300.0, participant="fig")
    log = read_trial(run_trial(spec, tmp_path)["path"])
    a = analyze_trial(log.frame, spec, log.meta)
    ax = plot_spectra(a).axes[0]
    lo, hi = ax.get_ylim()
    assert np.log10(hi / lo) <= 6.5 and "squared" in ax.get_ylabel()


def test_regions_have_distinct_colours_and_a_legend():
    import math

    from shiphandling.analysis.allocation.plots import plot_regions
    from shiphandling.shipdata.dp import LAYOUT_FILES, load_layout
    from shiphandling.sim.dp.allocation import ExplicitAllocator

    layout = load_layout(LAYOUT_FILES["table1"]).with_theta_max(math.radians(60))
    alloc = ExplicitAllocator.build(layout)
    fig = plot_regions(alloc, None, "Table 1, 60 deg", n=41)
    legend = fig.legends[0]
    assert [t.get_text() for t in legend.get_texts()] == [str(k) for k in range(alloc.n_regions)]
    colours = {tuple(round(c, 4) for c in h.get_facecolor()) for h in legend.legend_handles}
    assert len(colours) == alloc.n_regions                   # no colour stands for two regions


def test_a_wide_study_table_scrolls_inside_the_page():
    from shiphandling.analysis.report.html import page, table

    html = page("t", table([f"column {k}" for k in range(30)], [list(range(30))]))
    assert "<div class='wide'><table>" in html and ".wide{overflow-x:auto" in html


def test_screenshots_print_no_pygame_banner_and_example_outputs_are_ignored(tmp_path):
    import subprocess

    from helpers import ROOT

    r = run_cli("trial", "--screenshots", str(tmp_path / "shots"))
    assert r.returncode == 0, r.stderr
    assert "pygame" not in (r.stdout + r.stderr).lower() and "screenshots in" in r.stdout
    ignored = subprocess.run(["git", "check-ignore", "limits.png", "map.png", "figs/x.png",
                              "runs/shots-dp/a.png", "sensitivity/x.csv"], cwd=ROOT,
                             capture_output=True, text=True)
    assert len(ignored.stdout.split()) == 5
