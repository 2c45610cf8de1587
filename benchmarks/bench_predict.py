"""Prediction grids (``study predict``): predicted trials per second of participant models
on the batched core, against the virtual-study figure, the same kind of trial (human-limited
helmsmen, 10-minute trials, sea 'heavy') run one by one through the trial life cycle (what
``run --headless`` and ``simulate`` do, with CSV logs).

Models: BENCH_PREDICT_PARTICIPANTS (default 8) planted participants of sim.population,
fitted to their trials on the default study's four ships (fitting not timed), each
predicted on BENCH_PREDICT_SHIPS (default 10) ships with BENCH_PREDICT_DRAWS (default 40)
draws: 3200 predicted trials. The baseline is timed on BENCH_PREDICT_SAMPLE (default 8)
trials and extrapolated. One process, then 2 local workers.
"""
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[1] / "tests"))

from shiphandling.analysis.helmsman.participant_model import fit_participant  # noqa: E402
from shiphandling.experiments.limits.runner import Cell, cell_spec  # noqa: E402
from shiphandling.experiments.prediction import Condition, predict  # noqa: E402
from shiphandling.experiments.trial_run import run_trial  # noqa: E402

SHIPS = ["A10-4", "A10-10", "E10-5", "D10-10", "A10-20", "E10-15", "E10-20", "D10-25",
         "D25-25", "E25-20", "D5-5'", "E10-25"]


def main():
    from planted_participants import people_of, planted_trials, sea_of, ships_of

    n_people = int(os.environ.get("BENCH_PREDICT_PARTICIPANTS", "8"))
    n_ships = int(os.environ.get("BENCH_PREDICT_SHIPS", "10"))
    draws = int(os.environ.get("BENCH_PREDICT_DRAWS", "40"))
    k = int(os.environ.get("BENCH_PREDICT_SAMPLE", "8"))
    sea = sea_of("heavy")
    people = people_of(n_people)
    ev = planted_trials(people, ships_of(["A10-4", "A10-10", "E10-10", "E10-20"]), sea)
    models = [fit_participant(ev[p.id], p.id) for p in people]
    models = [m for m in models if m.predictable]
    targets = ships_of(SHIPS[:n_ships])
    requests = [(m, Condition(s, sea)) for m in models for s in targets]
    n = len(requests) * draws
    print(f"{len(models)} participant models x {len(targets)} ships x {draws} draws = {n} "
          "predicted 600-s trials")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        for j in range(k):
            p = people[j % len(people)]
            run_trial(cell_spec(Cell(targets[j % len(targets)], sea, p.id, p.number, p.traits,
                                     600.0, 60.0, 0.05, 1)), Path(tmp) / "one")
        per = (time.perf_counter() - t0) / k
    print(f"baseline, virtual trials one by one (life cycle, CSV logs): {per:.3f} s/trial = "
          f"{1 / per:6.1f} trials/s")
    for workers in (1, 2):
        t0 = time.perf_counter()
        predict(requests, draws, workers=workers)
        t = time.perf_counter() - t0
        print(f"study predict grid, batched, {workers} worker(s): {t:7.1f} s  {n / t:7.1f} "
              f"predicted trials/s  ratio {n / t * per:6.1f}x")


if __name__ == "__main__":
    main()
