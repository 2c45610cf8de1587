"""The limits study (``study limits``): a G x G ship grid x P virtual participants x
10-minute trials on the batched core with 2 local workers, against running the same
trials one by one through the trial life cycle (what ``simulate`` does, with CSV logs).

The one-by-one baseline is timed on a sample of BENCH_LIMITS_SAMPLE trials (default 10)
of the same grid and extrapolated to all trials; the batched run is timed whole.
G = BENCH_LIMITS_GRID (default 15), P = BENCH_LIMITS_PARTICIPANTS (default 20), linear
steering, sea 'standard'.
"""
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from shiphandling.experiments.trial_run import run_trial
from shiphandling.experiments.limits.runner import cell_spec
from shiphandling.experiments.limits.study import LimitsSpec, build_cells, run_limits, sample_indices
from shiphandling.shipdata.seas import load_sea


def main():
    g = int(os.environ.get("BENCH_LIMITS_GRID", "15"))
    p = int(os.environ.get("BENCH_LIMITS_PARTICIPANTS", "20"))
    k = int(os.environ.get("BENCH_LIMITS_SAMPLE", "10"))
    spec = LimitsSpec(seas=(load_sea("standard"),),
                      L_over_V=tuple(np.round(np.geomspace(4, 60, g), 2)),
                      widths_deg=tuple(np.round(np.linspace(1, 28, g), 2)),
                      participants=p, styles=("linear",),
                      sensitivity_lead_limits_deg=())    # the trials of one population
    cells = build_cells(spec)
    n = len(cells)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        sample = sample_indices(n, k)
        t0 = time.perf_counter()
        for j in sample:
            run_trial(cell_spec(cells[j]), tmp / "one-by-one")
        per_trial = (time.perf_counter() - t0) / len(sample)
        t_loop = per_trial * n
        print(f"{g} x {g} ships x {p} participants = {n} trials of {spec.duration_s:g} s "
              f"({int(spec.duration_s / spec.dt)} steps each)")
        print(f"baseline one by one (life cycle, CSV logs): {per_trial:.3f} s/trial on "
              f"{len(sample)} trials -> {t_loop:8.0f} s for all ({t_loop / 60:.1f} min)")
        t0 = time.perf_counter()
        res = run_limits(spec, tmp / "limits", workers=2)
        t = time.perf_counter() - t0
        print(f"study limits, batched, 2 workers:          {t:8.1f} s  {n / t:7.1f} trials/s  "
              f"ratio {t_loop / t:6.1f}x  (includes tables, identification and figures)")
        lost = res.ships["lost_fraction"].mean() * 100
        print(f"(control lost in {lost:.0f} % of trials)")


if __name__ == "__main__":
    main()
