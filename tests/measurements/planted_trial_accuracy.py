"""Measurement, not a test (issue 32 item 4): the local loop estimate of each trial of the
planted virtual participants of issue 36 (tests/planted_participants.py) against the
truth of the planted operator on that ship, and what widens its intervals. Run from
tests/ with the venv's python::

    python measurements/planted_trial_accuracy.py [SEAS] [FAMILIES]

SEAS: comma-separated (default heavy,heavy-120); FAMILIES: ';'-separated keys of
measurements/prediction_accuracy.FAMILIES (default all). 8 participants of population
2026, each steering each ship of the family once (20 minutes on the L/V 25 ships, 10
elsewhere), as prediction_accuracy.py does. Prints one row per case:

- trials whose loop is identified (and not flagged nonlinear or time-varying);
- the margin's mean error and rms error against the planted operator's, in deg;
- the rms of the z-scores, error / (half-width / 1.96): 1 for intervals that mean what
  they say, under 1 for intervals too wide;
- the coverage of the truth by the 95 % intervals;
- the median of s2 / s2_true: the local fit's residual variance (what its intervals
  scale with) over the remnant's own variance in the window, D_j - G_true E_j with the
  planted describing function, the leakage polynomial projected out. Over 1, the
  residual holds more than the remnant;
- the margin's mean and rms error of ordinary least squares on the same lines and local
  model (D_j regressed on E_j r^k and the leakage terms, no instrument), at the same
  trials: what the instrument costs in spread and buys in bias.
"""
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1]))
sys.path.insert(0, str(Path(__file__).parent))

import shiphandling.analysis.helmsman.local_loop as LL  # noqa: E402
import shiphandling.analysis.helmsman.trial as T  # noqa: E402
from planted_participants import people_of, sea_of, ships_of  # noqa: E402
from prediction_accuracy import FAMILIES  # noqa: E402
from shiphandling.experiments.limits.runner import Cell, cell_spec, run_cells  # noqa: E402
from shiphandling.experiments.limits.study import history_frame  # noqa: E402
from shiphandling.experiments.prediction import _loop_of  # noqa: E402
from shiphandling.sim.human_operators import adapt  # noqa: E402

BAD = {"nonlinear", "time_varying"}


def _lines(i, e, d, dt, omega, R=None):
    """(DFT lines of i, e, d, line spacing, R) of the local estimate around ``omega``;
    R as local_loop chooses it unless given."""
    n, dw, R_chosen = LL._record_lines(i, e, d, dt, omega)
    return (*LL._record_spectra(i, e, d, n), dw, R or R_chosen)


def least_squares_margin(i, e, d, dt, ship, loc) -> float:
    """The margin of the local model fitted by ordinary least squares on the lines the
    local estimate ``loc`` ended on (NaN when it does not cross |L| = 1)."""
    I, E, D, dw, R = _lines(i, e, d, dt, loc.crossover_rad_s, (loc.lines - 1) // 2)
    kc, lo, hi, X, _, _ = LL._design(I, E, int(round(loc.crossover_rad_s / dw)), R)
    g = np.linalg.lstsq(X, D[lo:hi], rcond=None)[0][:LL.G_ORDER + 1]
    m = LL._measures(g, kc, R, dw, ship, np.radians(loc.helmsman_lead_deg))
    return float("nan") if m is None else float(m[2])


def residual_ratio(i, e, d, dt, omega_start, law) -> float:
    """s2 of the local fit at the Welch crossover's window over the planted remnant's."""
    I, E, D, dw, R = _lines(i, e, d, dt, omega_start)
    kc, lo, hi, X, Z, T = LL._design(I, E, int(round(omega_start / dw)), R)
    full = np.linalg.solve(Z.conj().T @ X, Z.conj().T @ D[lo:hi])
    s2 = float(np.sum(np.abs(D[lo:hi] - X @ full) ** 2)) / (hi - lo - X.shape[1])
    G_true = np.array([complex(law.describing_function(w)) for w in dw * np.arange(lo, hi)])
    Q, _ = np.linalg.qr(T)
    N = D[lo:hi] - G_true * E[lo:hi]
    N = N - Q @ (Q.conj().T @ N)
    return s2 / (float(np.sum(np.abs(N) ** 2)) / (hi - lo - T.shape[1]))


def case(sea_name: str, family: str) -> str:
    sea, ships = sea_of(sea_name), ships_of(FAMILIES[family])
    duration = 1200.0 if family == "L/V 25" else 600.0
    people = people_of(8, 2026)
    cells = [Cell(ship, sea, p.id, p.number, p.traits, duration, 60.0, 0.05, 7)
             for p in people for ship in ships]
    res = run_cells(cells, keep=tuple(range(len(cells))))
    errors, z, hits, ratios, ls_errors = [], [], 0, [], []
    for j, c in enumerate(cells):
        seen = []
        orig = T.local_loop

        def spy(*a, **k):
            seen.append(a)
            return orig(*a, **k)
        T.local_loop = spy
        try:
            a = T.analyze_trial(history_frame(res.histories[j], c.dt), cell_spec(c),
                                {"status": "complete"}, key=f"{c.participant}/{c.ship.name}")
        finally:
            T.local_loop = orig
        law = adapt(c.traits, c.ship, c.dt)
        if seen:
            i, e, d, dt, _, omega_start = seen[0][:6]
            ratios.append(residual_ratio(i, e, d, dt, omega_start, law))
        loc = a.local
        if loc is None or not loc.identified or BAD & set(a.flags):
            continue
        truth = _loop_of(law, c.ship)[1]
        lo, hi = loc.phase_margin_ci_deg
        err = loc.phase_margin_deg - truth
        errors.append(err)
        z.append(err / ((hi - lo) / 2 / 1.96))
        hits += lo <= truth <= hi
        ls_errors.append(least_squares_margin(*seen[0][:5], loc) - truth)
    errors, ls = np.array(errors), np.array(ls_errors)
    ls = ls[np.isfinite(ls)]
    if not errors.size:
        return f"| {sea_name} | {family} | 0 of {len(cells)} | - | - | - | - | - | - |"
    return (f"| {sea_name} | {family} | {errors.size} of {len(cells)} | {errors.mean():+.2f} | "
            f"{np.sqrt(np.mean(errors ** 2)):.2f} | {np.sqrt(np.mean(np.square(z))):.2f} | "
            f"{hits / errors.size:.2f} | {np.median(ratios):.2f} | "
            f"{ls.mean():+.2f} / {np.sqrt(np.mean(ls ** 2)):.2f} |")


def main(argv):
    seas = argv[0].split(",") if argv else ["heavy", "heavy-120"]
    families = argv[1].split(";") if len(argv) > 1 else list(FAMILIES)
    print("| sea | ships | identified | margin mean error | rms error | z rms | coverage | "
          "s2 / s2_true (median) | least squares: mean / rms error |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for sea_name in seas:
        for family in families:
            print(case(sea_name, family), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
