"""Per-tau time of the explicit allocator against online QP solvers, on Table 1's layout
at 90, 60 and 30 deg sectors.

Baselines, each taking tau to T_ex (A+ tau + V2 c) as the allocators do:

- raw quadprog (Goldfarb-Idnani), cold: ``solve_qp(I, 0, -B^T, -D tau)``;
- daqp (dual active set), warm: one ``daqp.Model`` updated with the new bounds D tau, so
  each solve starts from the previous active set (the best case for an online QP when
  tau changes little); also timed as the bare ``update`` + ``solve`` with the bounds
  computed beforehand (solver only: no data preparation, no T_ex);
- the project's QPAllocator (quadprog behind input checks and the Allocation record).

Timed: ``ExplicitAllocator.allocate_floats`` (plain floats, sim.dp.float_law),
``allocate`` (numpy arrays, what the DP plant logs) and ``allocate_batch`` on 100,000.
Commands are random in the unit cube (no coherence between calls, so the explicit
allocator's search order and daqp's warm start get no help from the sequence).
Targets (issue 21): allocate_floats <= 2 us per tau and >= 2x faster than warm daqp;
batch <= 0.25 us per tau. daqp is a benchmark-only dependency (``pip install -e
'.[bench]'``; ``make bench`` installs it).
"""
import math
import timeit

import numpy as np

from shiphandling.shipdata.dp import load_layout
from shiphandling.sim.dp.allocation import ExplicitAllocator, QPAllocator

N_SCALAR, N_BATCH, REPEAT = 3000, 100_000, 7


def per_tau(fn, n: int) -> float:
    """Best of REPEAT runs of ``fn`` (which handles n taus), in us per tau."""
    return min(timeit.repeat(fn, number=1, repeat=REPEAT)) / n * 1e6


def quadprog_loop(layout, taus):
    import quadprog

    B, D, V2, Ap = layout.B, layout.D, layout.svd[3], layout.A_pinv
    m = B.shape[1]
    I, zero, C = np.eye(m), np.zeros(m), np.ascontiguousarray(-B.T)

    def run():
        for t in taus:
            c = quadprog.solve_qp(I, zero, C, -(D @ t), 0)[0]
            Ap @ t + V2 @ c
    return run


def daqp_loops(layout, taus):
    """(complete allocation, solver only) loops of a warm daqp Model, or None."""
    try:
        import daqp
    except ImportError:
        return None
    B, D, V2, Ap = layout.B, layout.D, layout.svd[3], layout.A_pinv
    m = B.shape[1]
    model = daqp.Model()
    lower = np.full(B.shape[0], -1e30)
    model.setup(np.eye(m), np.zeros(m), np.ascontiguousarray(B), D @ taus[0], lower)
    bounds = [np.ascontiguousarray(D @ t) for t in taus]

    def complete():
        for t in taus:
            model.update(bupper=D @ t)
            c = model.solve()[0]
            Ap @ t + V2 @ c

    def solver_only():
        for b in bounds:
            model.update(bupper=b)
            model.solve()
    # the solutions agree with quadprog's (a sanity check of the baseline)
    model.update(bupper=D @ taus[1])
    c = model.solve()[0]
    ref = QPAllocator(layout).solve_c(taus[1])[0]
    assert np.allclose(c, ref, atol=1e-8), (c, ref)
    return complete, solver_only


def main():
    rng = np.random.default_rng(0)
    taus = rng.uniform(-1, 1, (N_SCALAR, 3))
    floats = taus.tolist()
    batch = rng.uniform(-1, 1, (N_BATCH, 3))
    for deg in (90, 60, 30):
        lay = load_layout().with_theta_max(math.radians(deg))
        ex, qp = ExplicitAllocator.build(lay), QPAllocator(lay)
        fast = ex.allocate_floats

        def scalar():
            for x, y, n in floats:
                fast(x, y, n)

        t_floats = per_tau(scalar, N_SCALAR)
        t_numpy = per_tau(lambda: [ex.allocate(t) for t in taus], N_SCALAR)
        t_batch = per_tau(lambda: ex.allocate_batch(batch), N_BATCH)
        t_quadprog = per_tau(quadprog_loop(lay, taus), N_SCALAR)
        t_wrapper = per_tau(lambda: [qp.allocate(t) for t in taus], N_SCALAR)
        loops = daqp_loops(lay, taus)
        print(f"theta_max {deg} deg: {ex.n_regions} regions, "
              f"{100 * ex.table.resolved_fraction:.1f} % of directions resolved by the table")
        print(f"  baselines: raw quadprog {t_quadprog:5.2f} us/tau; project QPAllocator "
              f"{t_wrapper:5.2f} us", end="")
        if loops is None:
            print("; daqp not installed (pip install -e '.[bench]')")
            t_daqp = None
        else:
            t_daqp, t_solver = (per_tau(f, N_SCALAR) for f in loops)
            print(f"; warm daqp {t_daqp:5.2f} us (solver call alone {t_solver:5.2f} us)")
        verdict = "meets" if t_floats <= 2.0 else "misses"
        line = (f"  explicit allocate_floats {t_floats:5.2f} us/tau ({verdict} <= 2 us): "
                f"{t_quadprog / t_floats:4.1f}x raw quadprog")
        if t_daqp is not None:
            ok = "meets" if t_daqp / t_floats >= 2.0 else "misses"
            line += (f", {t_daqp / t_floats:4.1f}x warm daqp ({ok} >= 2x), "
                     f"{t_solver / t_floats:4.1f}x its solver call alone")
        print(line)
        print(f"  explicit allocate (numpy arrays, the DP plant's) {t_numpy:5.2f} us/tau")
        verdict = "meets" if t_batch <= 0.25 else "misses"
        print(f"  explicit allocate_batch of {N_BATCH:,}: {t_batch:5.3f} us/tau ({verdict} "
              f"<= 0.25 us; {t_quadprog / t_batch:4.0f}x faster than raw quadprog)")


if __name__ == "__main__":
    main()
