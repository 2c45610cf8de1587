"""The allowable limits by simulation (issue 20): human-limited virtual helmsmen, their
population, the batched study and its checks."""

from __future__ import annotations

import json
import math
from dataclasses import replace

import control
import numpy as np
import pandas as pd
import pytest
from helpers import run_cli

from shiphandling.analysis.helmsman.limits_checks import (
    VERDICTS,
    bangbang_same_ordering,
    judge,
    lag_past_40,
    lead_at_half_loss,
    loss_past_30,
)
from shiphandling.experiments.trial_run import run_trial
from shiphandling.experiments.limits.grid import chart_ship
from shiphandling.experiments.limits.runner import Cell, LossCriterion, cell_spec, run_cells
from shiphandling.experiments.trial_log import read_trial
from shiphandling.shipdata.seas import load_sea
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.frequency import phase_compensation, plant_response
from shiphandling.sim.human_operators import HumanTraits, adapt
from shiphandling.sim.population import draw_traits, population, with_style
from shiphandling.sim.units import DEG
from shiphandling.specs.operators import OperatorError, operator_from_table

DT = 0.05


def _cell(ship, sea, participant, duration=120.0, run_in=10.0, seed=3):
    return Cell(ship, sea, participant.id, participant.number, participant.traits, duration,
                run_in, DT, seed)


# ------------------------------------------------------------------ population
def test_population_is_reproducible_by_seed_and_id():
    small, large = population(3, seed=5), population(40, seed=5)
    assert [p.traits for p in small] == [p.traits for p in large[:3]]
    assert draw_traits(5, 17) == large[16].traits                   # by id, in any order
    assert population(3, seed=6)[0].traits != small[0].traits      # the seed matters
    lead = np.array([p.traits.lead_max_rad for p in large]) / DEG
    assert lead.min() >= 10 and lead.max() <= 60
    # drawn around the thesis's "about 30 deg"
    assert 24 < np.median(lead) < 36
    tau = np.array([p.traits.tau_s for p in large])
    assert tau.min() >= 0.2 and tau.max() <= 0.6


def test_linear_law_gives_the_lead_it_claims_and_crosses_over_at_omega_theta_c():
    """The adapted G_H's phase at omega_c is the lead it reports (at most lead_max),
    and python-control finds the loop's gain crossover at omega_c = omega_theta_c."""
    for name in ("A10-4", "A10-20", "E10-10", "D10-25"):
        ship = load_ship(name)
        traits = HumanTraits()                                    # the median person
        law = adapt(traits, ship, DT)
        assert law.omega_c == pytest.approx(phase_compensation(ship).omega, rel=1e-12)
        assert law.lead_rad <= traits.lead_max_rad + 1e-12
        assert np.angle(law.describing_function(law.omega_c)) == pytest.approx(law.lead_rad, abs=1e-9)
        w = np.logspace(-3, 1, 4000)
        loop = control.frd(law.describing_function(w) * plant_response(ship, w), w)
        _, _, _, _, wcp, _ = control.stability_margins(loop, returnall=False)
        assert wcp == pytest.approx(law.omega_c, rel=0.01), name


def test_lead_is_bounded_by_the_human_maximum():
    ship = load_ship("D5-25")                                     # needs ~52 deg
    law = adapt(HumanTraits(lead_max_rad=30 * DEG), ship, DT)
    assert law.lead_limited and law.lead_rad == pytest.approx(30 * DEG)
    easy = adapt(HumanTraits(lead_max_rad=30 * DEG), load_ship("A40-10"), DT)
    assert not easy.lead_limited


# ------------------------------------------------------------- batched = alone
def test_a_cell_in_a_batch_equals_its_logged_trial_to_the_bit(tmp_path):
    sea = load_sea("standard")
    people = population(3, seed=3)
    cells = [_cell(load_ship("A10-10"), sea, people[0]),
             _cell(chart_ship(10, 15), sea, with_style(people[1], "bangbang")),
             _cell(load_ship("D5-25"), sea, with_style(people[2], "bangbang_deadzone")),
             _cell(chart_ship(20, 6), sea, people[2])]
    result = run_cells(cells, keep=(0, 1, 2))
    for j in (0, 1, 2):
        summary = run_trial(cell_spec(cells[j]), tmp_path / "trials")
        assert summary["status"] == "complete"
        frame = read_trial(summary["path"]).frame
        np.testing.assert_array_equal(frame["heading_rad"].to_numpy(), result.histories[j]["psi"])
        np.testing.assert_array_equal(frame["helm_cmd_rad"].to_numpy(), result.histories[j]["helm"])


def test_human_operator_from_a_protocol_table():
    op = operator_from_table({"kind": "human", "style": "bangbang", "lead_max_deg": 40})
    assert op.style == "bangbang" and op.lead_max_rad == pytest.approx(40 * DEG)
    with pytest.raises(OperatorError, match="style must be one of"):
        operator_from_table({"kind": "human", "style": "wild"})
    with pytest.raises(OperatorError, match="lead_max must be <= 85"):
        operator_from_table({"kind": "human", "lead_max_deg": 120})


# --------------------------------------------------------------- bang-bang
def test_bangbang_keeps_a_stable_ship_and_loses_an_unsteerable_one():
    sea = load_sea("standard")
    people = [with_style(p, "bangbang") for p in population(4, seed=2)]
    stable, unsteerable = load_ship("D25-0"), chart_ship(5, 25)       # -theta_c 52 deg
    cells = [_cell(s, sea, p, duration=600, run_in=30) for s in (stable, unsteerable) for p in people]
    r = run_cells(cells)
    assert not r.lost[:4].any() and r.rms_heading_deg[:4].max() < 3.0
    assert r.lost[4:].all() and r.rms_heading_deg[4:].min() > 15.0


def test_loss_criterion_is_the_running_rms():
    """A trial whose error stays small is kept; raising the window above the trial
    makes nothing lost; a bad criterion is refused."""
    sea = load_sea("standard")
    p = population(1, seed=2)[0]
    cells = [_cell(chart_ship(5, 25), sea, p, duration=300, run_in=30)]
    lost = run_cells(cells, LossCriterion(15.0, 60.0))
    assert lost.lost[0] and lost.max_window_rms_deg[0] > 15
    assert math.isfinite(lost.time_to_loss_s[0]) and 30 + 60 <= lost.time_to_loss_s[0] <= 300
    kept = run_cells(cells, LossCriterion(lost.max_window_rms_deg[0] + 1, 60.0))
    assert not kept.lost[0] and math.isnan(kept.time_to_loss_s[0])
    with pytest.raises(ValueError, match="loss threshold"):
        LossCriterion(-1, 60)


# ------------------------------------------------------------ identification
@pytest.mark.slow
def test_identified_crossover_lies_near_the_least_lag_frequency():
    """Simulated trials of the median person, identified by (2.6) from their
    histories, cross over within 15 % of omega_theta_c on several ships; a trial whose
    loop the analysis cannot bound is withheld with its flag instead (at most one of
    the four: on A10-10 the margin's interval spans about +-45 deg)."""
    from shiphandling.experiments.limits.study import identify

    sea = load_sea("heavy-120")
    median = population(1, seed=1)[0]
    median = replace(median, traits=HumanTraits(remnant_rms_rad=0.5 * DEG))
    ships = [load_ship("A10-4"), load_ship("A10-10"), chart_ship(10, 15), chart_ship(5, 6)]
    cells = [_cell(s, sea, median, duration=1200, run_in=30) for s in ships]
    r = run_cells(cells, keep=tuple(range(len(cells))))
    withheld = 0
    for j, c in enumerate(cells):
        got = identify(c, r.histories[j])
        wc, w0 = got["identified_crossover_radps"], got["omega_theta_c_radps"]
        if wc is not None and np.isnan(wc):
            assert {"loop_unidentified", "interval_unbounded"} & set(got["flags"]), got
            withheld += 1
            continue
        assert wc is not None and abs(wc / w0 - 1) < 0.15, (c.ship.name, wc, w0)
    assert withheld <= 1


# ---------------------------------------------------------------------- CLI
def test_study_limits_writes_charts_tables_and_checks(tmp_path):
    out = tmp_path / "lim"
    r = run_cli("study", "limits", "--out", str(out), "--L-over-V", "5,20", "--widths", "2,20",
                "--participants", "2", "--duration", "180", "--log-sample", "1")
    assert r.returncode == 0, r.stderr
    for name in ("limits_chart.png", "limits_scores.png", "limits_crossover.png",
                 "limits_grid.csv", "limits_ships.csv", "limits_checks.json"):
        assert (out / name).stat().st_size > 0, name
    import pandas as pd

    grid = pd.read_csv(out / "limits_grid.csv")
    assert len(grid) == 2 * 2 * 2 * 2                 # ships x styles x participants
    assert set(grid["loop_width_deg"].round(6)) == {2.0, 20.0}
    checks = json.loads((out / "limits_checks.json").read_text())
    assert {c["holds"] for c in checks} <= {True, False, None}
    assert {c["verdict"] for c in checks} <= set(VERDICTS)
    for c in checks:                          # the terminal says what the JSON says
        assert f"[{c['verdict']}] {c['claim']}" in r.stdout
    assert "logged: P001/" in r.stdout
    assert run_cli("analyze", str(out / "trials")).returncode == 0


@pytest.mark.parametrize("args, message", [
    (["--styles", "wild"], "--styles must be"),
    (["--duration", "60", "--run-in", "60"], "must be shorter than --duration"),
    (["--sea", "nowhere"], "nowhere"),
    (["--widths", "0,5"], "--widths must be numbers > 0"),
    (["--duration", "100", "--lost-window", "90"], "--lost-window"),
    (["--ships", "NOPE"], "unknown ship 'NOPE'"),
    (["--sensitivity", "5,45"], "--sensitivity must be lead-limit means within 10-60 deg"),
    (["--lead-limit", "90"], "--lead-limit"),
])
def test_study_limits_refuses_bad_input(tmp_path, args, message):
    r = run_cli("study", "limits", "--out", str(tmp_path / "x"), *args)
    assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr


def test_study_limits_refuses_a_file_as_out(tmp_path):
    f = tmp_path / "f"
    f.write_text("keep me")
    r = run_cli("study", "limits", "--out", str(f), "--participants", "1")
    assert r.returncode == 2 and "is a file" in r.stderr and f.read_text() == "keep me"


def test_dask_and_local_runs_give_the_same_grid(tmp_path):
    """The same study on a Dask cluster and in local processes: identical tables."""
    from dask.distributed import Client, LocalCluster

    from shiphandling.experiments.limits.study import LimitsSpec, run_limits

    spec = LimitsSpec(seas=(load_sea("standard"),), L_over_V=(10.0,), widths_deg=(6.0, 20.0),
                      participants=2, duration_s=120.0, run_in_s=10.0)
    local = run_limits(spec, tmp_path / "local", workers=2)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        dask = run_limits(spec, tmp_path / "dask", scheduler=client)
    for name in ("limits_grid.csv", "limits_identified.csv", "limits_checks.json"):
        assert (tmp_path / "local" / name).read_bytes() == (tmp_path / "dask" / name).read_bytes()
    assert len(local.trials) == len(dask.trials) == 8


def test_the_printed_and_the_json_half_loss_figures_are_the_same(tmp_path):
    """One run printed "half or more lost from 34.0 deg" (the first ship lost by half)
    while its JSON said 32.0 deg (interpolated): one figure now, in both. (And ``--json``
    of a run with one style exited 2 on a NaN in the checks, after writing its files.)"""
    import re

    args = ["study", "limits", "--L-over-V", "5,20", "--widths", "5,30", "--participants", "2",
            "--duration", "180", "--styles", "linear"]
    text = run_cli(*args, "--out", str(tmp_path / "a"))
    data = run_cli(*args, "--out", str(tmp_path / "b"), "--json")
    assert text.returncode == 0 and data.returncode == 0, text.stderr + data.stderr
    loss = json.loads(data.stdout)["loss"]
    assert loss and {(x["sea"], x["style"]) for x in loss}
    for x in loss:
        line = next(l for l in text.stdout.splitlines() if f"{x['sea']}, {x['style']}:" in l)
        half = x["required_lead_at_half_loss_deg"]
        if half is None:
            assert "no ship lost by half" in line
        else:
            assert re.search(r"half lost at ([\d.]+) deg", line).group(1) == f"{half:.1f}"
        assert f"{x['lost_fraction'] * 100:.0f} %" in line
    checks = {c["claim"][:30]: c for c in json.loads(data.stdout)["checks"]}
    past_30 = next(c for k, c in checks.items() if k.startswith("loss of control (linear"))
    pooled = past_30["evidence"]["required_lead_at_half_loss_deg"]
    if len(loss) == 1:                              # one sea: the check's figure is the line's
        assert pooled == loss[0]["required_lead_at_half_loss_deg"]


# ------------------------------------------------- verdicts that can fail (issue 33 item 5)
def _ships(leads, lost, style="linear", rudder=None, heading=None, widths=None, lv=10.0):
    """A limits_ships table of crafted ships: required lead, lost fraction, scores."""
    n = len(leads)
    rudder = rudder if rudder is not None else [2 + 20 * f for f in lost]
    heading = heading if heading is not None else [1 + 15 * f for f in lost]
    return pd.DataFrame({
        "ship": [f"S{i}" for i in range(n)], "sea": "standard", "style": style,
        "L_over_V_s": lv, "L_over_V_group_s": lv,
        "loop_width_deg": widths if widths is not None else np.linspace(2, 25, n),
        "theta_c_deg": [-x for x in leads], "required_lead_deg": leads,
        "rms_heading_deg_median": heading, "rms_rudder_deg_median": rudder,
        "lost_fraction": lost})


LEADS = [10, 18, 24, 30, 37, 42, 48]


def test_a_claim_that_holds_whatever_its_premise_is_by_construction():
    """With the lead-limit mean at 20 and 45 deg the half-lost point moved to 25.8 and
    32.0 deg and "loss rises past 30 deg" still said holds: a check that cannot fail."""
    at = {20.0: [0, 0, 0.2, 0.6, 0.9, 1, 1], 30.0: [0, 0, 0.1, 0.5, 0.8, 1, 1],
          45.0: [0, 0, 0, 0.4, 0.6, 0.9, 1]}
    tables = {v: _ships(LEADS, lost) for v, lost in at.items()}
    here = loss_past_30(tables[30.0])
    sweep = [(v, loss_past_30(t)) for v, t in tables.items()]
    assert all(c["holds"] for _, c in sweep)
    judged = judge(here, sweep)
    assert judged["verdict"] == "by construction" and judged["premise"]
    assert [x["required_lead_at_half_loss_deg"] for x in judged["sweep"]] == [
        c["evidence"]["required_lead_at_half_loss_deg"] for _, c in sweep]
    # the premise moves the finding: at 45 deg the ships are kept well past 35 deg
    tables[45.0] = _ships(LEADS, [0, 0, 0, 0, 0.1, 0.2, 0.4])
    sweep = [(v, loss_past_30(t)) for v, t in tables.items()]
    assert judge(here, sweep)["verdict"] == "holds"
    assert judge(loss_past_30(tables[45.0]), sweep)["verdict"] == "does not hold"
    assert judge(here)["verdict"] == "holds"                     # no sweep: as measured


def test_the_40_deg_line_is_tested():
    hard = _ships(LEADS, [0, 0, 0.1, 0.3, 0.7, 0.9, 1.0])
    assert lag_past_40(hard)["holds"] is True
    kept = _ships(LEADS, [0, 0, 0, 0, 0.1, 0.3, 0.5])          # kept past 40 deg
    assert lag_past_40(kept)["holds"] is False
    calm = _ships(LEADS, [0, 0, 0.1, 0.3, 0.7, 0.9, 1.0], rudder=[5] * 7, heading=[2] * 7)
    assert lag_past_40(calm)["holds"] is False                 # lost, but no rise in the scores
    assert lag_past_40(_ships(LEADS[:4], [0, 0, 0, 0.2]))["holds"] is None
    sweep = [(20.0, lag_past_40(hard)), (30.0, lag_past_40(hard)), (45.0, lag_past_40(kept))]
    assert judge(lag_past_40(hard), sweep)["verdict"] == "holds"


def test_bang_bang_loss_on_easy_ships_contradicts_the_seed():
    """The simulated bang-bang helmsmen lost half or more of their trials on ships
    needing 11.6-20.7 deg where the seed's held to about 30 deg, and the verdict said
    holds (rho 0.82): it now says contradicts, with the ships."""
    linear = _ships(LEADS, [0, 0, 0.1, 0.5, 0.8, 1, 1])
    bad = _ships(LEADS, [0, 0.6, 0.5, 0.8, 1, 1, 1], style="bangbang")
    c = judge(bangbang_same_ordering(pd.concat([linear, bad])))
    assert c["verdict"] == "contradicts" and c["holds"] is False
    assert [x["ship"] for x in c["evidence"]["ships_under_25_deg_lost_by_half"]] == ["S1", "S2"]
    good = _ships(LEADS, [0, 0, 0.2, 0.5, 0.9, 1, 1], style="bangbang")
    assert judge(bangbang_same_ordering(pd.concat([linear, good])))["verdict"] == "holds"


def test_study_limits_judges_each_claim_on_its_premise(tmp_path):
    """A run of the grid: the claims resting on the lead limit carry the sweep (20, 30
    and 45 deg), the crossover claim is by construction (the virtual helmsmen are built
    to cross over at omega_theta_c), and the terminal prints what the JSON says."""
    r = run_cli("study", "limits", "--out", tmp_path / "l", "--L-over-V", "10,20", "--widths",
                "6,15,25", "--participants", "4", "--duration", "300", "--json")
    assert r.returncode == 0, r.stderr
    checks = {c["claim"][:25]: c for c in json.loads(r.stdout)["checks"]}
    for c in checks.values():
        assert c["verdict"] in VERDICTS and "premise" in c
    past_30 = next(c for k, c in checks.items() if k.startswith("loss of control"))
    assert [x["lead_limit_mean_deg"] for x in past_30["sweep"]] == [20.0, 30.0, 45.0]
    assert past_30["verdict"] == ("by construction" if all(x["holds"] for x in past_30["sweep"])
                                  else {True: "holds", False: "does not hold", None:
                                        "not enough data"}[past_30["holds"]])
    by_loss = {x["lost_deg"]: x for x in past_30["loss_criterion_sweep"]}
    assert list(by_loss) == [10.0, 15.0, 20.0]                  # the same trials, judged again
    grid = pd.read_csv(tmp_path / "l" / "limits_grid.csv")
    grid = grid[grid["style"] == "linear"]
    for x in (10.0, 20.0):                  # each trial's largest running rms, thresholded here
        ships = (grid.assign(lost_fraction=grid["max_window_rms_deg"] > x)
                 .groupby("ship").agg(required_lead_deg=("required_lead_deg", "first"),
                                      lost_fraction=("lost_fraction", "mean")).reset_index())
        half = lead_at_half_loss(ships)
        got = by_loss[x]["required_lead_at_half_loss_deg"]
        assert (got is None and math.isnan(half)) or got == pytest.approx(half), x
    cross = next(c for k, c in checks.items() if k.startswith("the identified crossover"))
    assert cross["verdict"] in ("by construction", "does not hold", "not enough data")
    assert "crossover_scale" in cross["premise"]
    none = run_cli("study", "limits", "--out", tmp_path / "n", "--L-over-V", "10", "--widths",
                   "6,25", "--participants", "2", "--duration", "300", "--sensitivity", "none",
                   "--json")
    assert all("sweep" not in c for c in json.loads(none.stdout)["checks"])

