"""Issue 32 items 3-4 on logs from a simulator the project has never seen
(tests/foreign_simulator.py: its own integrator, a resonant plus wind-like disturbance
in the time domain, a second-order remnant), brought in with ``trials import`` and
analysed like any log: McRuer and PID-form helmsmen on A10-10, 10 minutes, 20 seeds,
without a remnant and with 1 deg. The truth is the simulated helmsman's own describing
function with the ship model the analysis uses."""
import multiprocessing
import tempfile
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

SEEDS = range(20)
CASES = {"mcruer": ("mcruer", 0.0), "pid": ("pid", 0.0),
         "mcruer-remnant": ("mcruer", 1.0), "pid-remnant": ("pid", 1.0)}
SHIP = "A10-10"


def _case(args):
    """(truth, the analyses' JSON dicts) of one case: simulated, written as the CSVs
    another lab sends, imported into a study and analysed from there."""
    import foreign_simulator as F
    from synthetic_operators import operator_for

    from shiphandling.analysis.helmsman.trial import AnalysisOptions
    from shiphandling.experiments.analyze import analyze_folder
    from shiphandling.experiments.foreign import import_trial
    from shiphandling.shipdata.ships import load_ship

    op, remnant = args
    ship = load_ship(SHIP)
    h = operator_for(op, ship)
    tau = h.n_delay * h.dt
    frames = F.simulate(ship, h.num, h.den, tau, 600.0, SEEDS, remnant)
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed, frame in zip(SEEDS, frames):
            csv = Path(tmp) / f"{op}-{seed}.csv"
            frame.to_csv(csv, index=False)
            imported = import_trial(csv, Path(tmp) / "study", SHIP, "heavy", "lab-1",
                                    f"{op}-{seed}", source="tests/foreign_simulator.py")
            a, _, _ = analyze_folder(Path(imported["path"]), AnalysisOptions())
            out.append(a.to_dict(arrays=False))
    return F.true_loop(ship, h.num, h.den, tau), out


@pytest.fixture(scope="module")
def trials():
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        return dict(zip(CASES, pool.map(_case, CASES.values())))


MEASURES = (("crossover_rad_s", "crossover_ci_rad_s"), ("phase_margin_deg", "phase_margin_ci_deg"),
            ("helmsman_lead_deg", "helmsman_lead_ci_deg"))


def _errors(case):
    """Per reported trial: (crossover relative error, margin error deg, lead error deg),
    whether each interval holds the truth, and the margin interval's half-width."""
    truth, rows = case
    rep = [r for r in rows if r["phase_margin_deg"] is not None]
    scale = (truth[0], 1.0, 1.0)
    err = np.array([[(r[m] - t) / s for (m, _), t, s in zip(MEASURES, truth, scale)] for r in rep])
    inside = np.array([[r[ci][0] <= t <= r[ci][1] for (_, ci), t in zip(MEASURES, truth)]
                       for r in rep])
    half = np.array([(r["phase_margin_ci_deg"][1] - r["phase_margin_ci_deg"][0]) / 2 for r in rep])
    return err, inside, half


@pytest.mark.parametrize("case", ["mcruer", "pid"])
def test_noiseless_foreign_logs_unbiased_and_covered(trials, case):
    """Without a remnant every trial is reported, margin and lead within 0.5 deg and
    the crossover within 1 % of the truth in the mean, every interval holding it; no
    linear helmsman is flagged nonlinear or time-varying."""
    err, inside, _ = _errors(trials[case])
    assert len(err) == len(SEEDS)
    assert abs(err[:, 0].mean()) < 0.01 and np.abs(err[:, 1:].mean(axis=0)).max() < 0.5, err.mean(0)
    assert inside.all(), inside.mean(axis=0)
    flags = {f for r in trials[case][1] for f in r["flags"]}
    assert not flags & {"nonlinear", "time_varying"}, flags


@pytest.mark.parametrize("case", ["mcruer-remnant", "pid-remnant"])
def test_foreign_logs_with_remnant_unbiased_covered_and_not_too_wide(trials, case):
    """With a 1 deg remnant: at least 18 of 20 reported; mean margin and lead errors within
    0.5 deg plus 2.5 standard errors, the crossover's within 1 % plus 2.5 standard errors;
    each interval holds the truth in at least 17 of 20 (a 90 % rate gives that); the
    margin interval's median half-width at most 2.5 seed-to-seed sd (measured 1.5-1.9)."""
    err, inside, half = _errors(trials[case])
    assert len(err) >= 18, len(err)
    se = err.std(axis=0, ddof=1) / np.sqrt(len(err))
    assert abs(err[:, 0].mean()) < 0.01 + 2.5 * se[0], (err[:, 0].mean(), se[0])
    assert (np.abs(err[:, 1:].mean(axis=0)) < 0.5 + 2.5 * se[1:]).all(), (err.mean(0), se)
    assert inside.mean(axis=0).min() >= 0.85, inside.mean(axis=0)
    assert np.median(half) <= 2.5 * err[:, 1].std(ddof=1), (np.median(half), err[:, 1].std())
    assert not any("nonlinear" in r["flags"] for r in trials[case][1])


def test_the_foreign_simulator_is_its_own():
    """The simulator shares no code with the project's: nothing of ``shiphandling`` or
    of the test helmsmen's stepping is imported by it (it is given the ship's constants
    and the helmsman's coefficients, nothing else)."""
    import ast
    tree = ast.parse(Path(__file__).with_name("foreign_simulator.py").read_text())
    imported = {a.name.split(".")[0] for n in ast.walk(tree) if isinstance(n, ast.Import)
                for a in n.names}
    imported |= {n.module.split(".")[0] for n in ast.walk(tree)
                 if isinstance(n, ast.ImportFrom) and n.module}
    assert imported <= {"__future__", "numpy", "pandas", "scipy"}, imported
