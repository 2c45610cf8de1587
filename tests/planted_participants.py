"""Virtual participants whose operator and adaptation are planted (sim.population's
human-limited helmsmen), their trials analysed as a study's would be, and the truth a
prediction of them should give: what issue 36's validation runs on
(tests/test_participant_prediction.py, measurements/prediction_accuracy.py)."""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from shiphandling.analysis.helmsman.participant_model import (evidence_of, fit_participant,
                                                              without_ship)
from shiphandling.analysis.helmsman.trial import analyze_trial
from shiphandling.experiments.limits.runner import Cell, cell_spec, run_cells
from shiphandling.experiments.limits.study import history_frame
from shiphandling.experiments.prediction import Condition, _loop_of, predict
from shiphandling.sim.human_operators import adapt
from shiphandling.sim.population import population
from shiphandling.shipdata.seas import load_sea
from shiphandling.shipdata.ships import load_ship


def planted_trials(people, ships, sea, duration_s=600.0, run_in_s=60.0, dt=0.05, seed=7):
    """{participant id: [TrialEvidence]}: each of ``people`` (sim.population.Participant)
    steers each ship once; every trial analysed by analyze_trial."""
    cells = [Cell(ship, sea, p.id, p.number, p.traits, duration_s, run_in_s, dt, seed)
             for p in people for ship in ships]
    res = run_cells(cells, keep=tuple(range(len(cells))))
    out = {}
    for j, c in enumerate(cells):
        a = analyze_trial(history_frame(res.histories[j], dt), cell_spec(c), {"status": "complete"},
                          key=f"{c.participant}/{c.ship.name}")
        out.setdefault(c.participant, []).append(evidence_of(a))
    return out


TRUTH_BATCH = 400
"""Truth trials run together per call of run_cells (each a column of one batch)."""


def truths(cases, duration_s=600.0, run_in_s=60.0, dt=0.05, seeds=24, seed=99):
    """The planted operator on each ship of ``cases`` ([(traits, ship)]): its crossover,
    margin and lead (its describing function with the ship model), and the median rms
    heading error (the statistic a prediction gives) and the loss share of ``seeds``
    trials; the trials of every case run together, ``TRUTH_BATCH`` at a time."""
    cells = [Cell(ship, sea, "truth", 10_000 + k, traits, duration_s, run_in_s, dt, seed)
             for traits, ship, sea in cases for k in range(seeds)]
    rms, lost = [], []
    for start in range(0, len(cells), TRUTH_BATCH):
        res = run_cells(cells[start:start + TRUTH_BATCH])
        rms.append(res.rms_heading_deg)
        lost.append(res.lost)
    rms, lost = np.concatenate(rms).reshape(-1, seeds), np.concatenate(lost).reshape(-1, seeds)
    out = []
    for (traits, ship, _), r, gone in zip(cases, rms, lost):
        wc, pm, lead = _loop_of(adapt(traits, ship, dt), ship)
        out.append({"crossover_rad_s": wc, "phase_margin_deg": pm, "helmsman_lead_deg": lead,
                    "rms_heading_deg": float(np.median(r)), "p_lost": float(np.mean(gone))})
    return out


def loso(evidence, people, sea, draws=40, truth_seeds=24):
    """Leave-one-ship-out predictions of every participant against the truth: one dict
    per (participant, held-out ship) with the prediction, the truth and the flags."""
    requests, keys = [], []
    for p in people:
        trials = evidence[p.id]
        for t in trials:
            model = fit_participant(without_ship(trials, t.ship.name), p.id)
            keys.append((p, t, model))
            if model.predictable:
                requests.append((model, Condition(t.ship, sea, t.duration_s, t.run_in_s, t.dt)))
    preds = iter(predict(requests, draws) if requests else [])
    out, asked = [], []
    for p, t, model in keys:
        row = {"participant": p.id, "ship": t.ship.name, "predictable": model.predictable,
               "reason": model.reason}
        if model.predictable:
            pr = next(preds)
            row.update(prediction=pr.values, p_lost=pr.p_lost, flags=pr.flags)
            asked.append((row, (p.traits, t.ship, sea), (t.duration_s, t.run_in_s, t.dt)))
        out.append(row)
    for timing in {a[2] for a in asked}:           # run_cells needs one dt and duration
        group = [a for a in asked if a[2] == timing]
        for (row, _, _), true in zip(group, truths([a[1] for a in group], *timing,
                                                   seeds=truth_seeds)):
            row["truth"] = true
    return out


def people_of(n, seed=2026, style="linear", **overrides):
    return [replace(p, traits=replace(p.traits, **overrides)) if overrides else p
            for p in population(n, seed, style)]


def ships_of(names):
    return [load_ship(n) for n in names]


def sea_of(name):
    return load_sea(name)
