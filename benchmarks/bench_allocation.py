"""Per-tau time of the explicit allocator (scalar calls and a vectorised batch of 100,000)
against the online QP (quadprog) on Table 1's layout, at several sector angles.
Targets: vectorised explicit >= 5x faster per tau than the QP; scalar within 1.5x of it.
"""
import math
import time

import numpy as np

from shipdata.dp import load_layout
from sim.dp.allocation import ExplicitAllocator, QPAllocator


def per_call(fn, taus, repeat=5):
    best = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        for t in taus:
            fn(t)
        best.append((time.perf_counter() - t0) / len(taus))
    return float(np.median(best))


def main():
    rng = np.random.default_rng(0)
    scalar_taus = rng.uniform(-1, 1, (2000, 3))
    batch = rng.uniform(-1, 1, (100_000, 3))
    for deg in (90, 60, 30):
        lay = load_layout().with_theta_max(math.radians(deg))
        ex, qp = ExplicitAllocator.build(lay), QPAllocator(lay)
        t_qp = per_call(qp.allocate, scalar_taus)
        t_ex = per_call(ex.allocate, scalar_taus)
        times = []
        for _ in range(5):
            t0 = time.perf_counter()
            ex.allocate_batch(batch)
            times.append((time.perf_counter() - t0) / batch.shape[0])
        t_b = float(np.median(times))
        print(f"theta_max {deg:2d} deg ({ex.n_regions:2d} regions): qp {t_qp * 1e6:6.1f} us/tau, "
              f"explicit scalar {t_ex * 1e6:6.1f} us ({t_ex / t_qp:4.2f}x the QP's time; target "
              f"<= 1.5x), explicit batch {t_b * 1e6:6.2f} us/tau ({t_qp / t_b:5.0f}x faster; target >= 5x)")


if __name__ == "__main__":
    main()
