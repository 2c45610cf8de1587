"""Measurement, not a test (issue 32 items 3-4 on logs from elsewhere): crossover, margin
and lead of ``analyze`` on CSVs of tests/foreign_simulator.py brought in with
``trials import``, against the simulated helmsman's own describing function (the table
"Logs from a simulator the project has never seen" of docs/analysis.md). Run from
tests/ with the venv's python::

    python measurements/foreign_accuracy.py [CASES.json] [FIRST-LAST]

CASES.json: a list of [form, ship, duration s, remnant deg, disturbance keywords of
``foreign_simulator.disturbance``]; by default the table's. Seeds ``0-19`` unless given.
One line per case: trials reported, bias of each measure (with its standard error),
coverage of the three intervals and the margin's median half-width over the seed sd."""
import json
import multiprocessing
import sys
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1]))

WEAK = {"resonant_rms": 0.001, "wind_rms": 0.0006}
CASES = [(op, ship, dur, rem, {}) for ship in ("A10-10", "E10-10") for op in ("mcruer", "pid")
         for dur in (600, 1200) for rem in (0, 1)]
CASES += [(op, "A10-10", 600, 1, {"omega0": 0.6, "zeta": 0.1}) for op in ("mcruer", "pid")]
CASES += [("mcruer", "D5-5", 600, 1, WEAK), ("mcruer", "D5-5", 1200, 1, WEAK),
          ("pid", "D5-5", 600, 1, WEAK), ("mcruer", "E25-10", 1200, 1, WEAK)]


def case(args):
    """One case's line (module docstring)."""
    import tempfile

    import foreign_simulator as F
    from synthetic_operators import operator_for

    from shiphandling.analysis.helmsman.trial import AnalysisOptions
    from shiphandling.experiments.analyze import analyze_folder
    from shiphandling.experiments.foreign import import_trial
    from shiphandling.shipdata.ships import load_ship

    (op, ship_name, dur, rem, kw), seeds = args
    ship = load_ship(ship_name)
    h = operator_for(op, ship)
    tau = h.n_delay * h.dt
    wc, pm, lead = F.true_loop(ship, h.num, h.den, tau)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed, frame in zip(seeds, F.simulate(ship, h.num, h.den, tau, dur, seeds, rem, **kw)):
            csv = Path(tmp) / f"t{seed}.csv"
            frame.to_csv(csv, index=False)
            out = import_trial(csv, Path(tmp) / "study", ship_name, "heavy", "lab", f"t{seed}")
            a, _, _ = analyze_folder(Path(out["path"]), AnalysisOptions())
            rows.append(a.to_dict(arrays=False))
    rep = [r for r in rows if r["phase_margin_deg"] is not None]
    flags = dict(Counter(f for r in rows for f in r["flags"]))
    head = f"{op} {ship_name} {dur} s, remnant {rem} deg, {kw or 'resonant + wind'}:"
    if len(rep) < 2:
        return f"{head} {len(rep)} of {len(rows)} reported; flags {flags}"
    truth = (wc, pm, lead)
    e = np.array([[(r["crossover_rad_s"] / wc - 1) * 100, r["phase_margin_deg"] - pm,
                   r["helmsman_lead_deg"] - lead] for r in rep])
    ci = ("crossover_ci_rad_s", "phase_margin_ci_deg", "helmsman_lead_ci_deg")
    cov = np.array([[r[c][0] <= t <= r[c][1] for c, t in zip(ci, truth)] for r in rep]).mean(0)
    se = e.std(axis=0, ddof=1) / np.sqrt(len(e))
    half = np.median([(r[ci[1]][1] - r[ci[1]][0]) / 2 for r in rep])
    return (f"{head} {len(rep)} of {len(rows)} reported; crossover {e[:, 0].mean():+.2f} % "
            f"({se[0]:.2f}), margin {e[:, 1].mean():+.2f} ({se[1]:.2f}) deg, lead "
            f"{e[:, 2].mean():+.2f} deg; coverage crossover/margin/lead {cov.round(2).tolist()}; "
            f"half-width / seed sd {half / max(e[:, 1].std(ddof=1), 1e-12):.2f}; flags {flags}")


if __name__ == "__main__":
    cases = [tuple(c) for c in json.load(open(sys.argv[1]))] if len(sys.argv) > 1 else CASES
    first, last = (int(x) for x in sys.argv[2].split("-")) if len(sys.argv) > 2 else (0, 19)
    seeds = range(first, last + 1)
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        for line in pool.map(case, [(c, seeds) for c in cases]):
            print(line, flush=True)
