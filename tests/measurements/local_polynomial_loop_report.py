"""Runs tests/measurements/local_polynomial_loop.py over 3 seas x 2 ships x 2 operator
forms x 20 seeds (argument: remnant rms in deg; optional second: trial length s)."""
import sys, itertools, numpy as np
sys.path.insert(0, str(__import__("pathlib").Path(__file__).parents[1])); sys.path.insert(0, str(__import__("pathlib").Path(__file__).parent))
from local_polynomial_loop import lpm_loop
from synthetic_operators import simulate_many
from test_identification_quality import _true_loop as true_loop
from concurrent.futures import ProcessPoolExecutor
import multiprocessing

from shiphandling.sim.units import DEG


def signals(r):
    """(i, e, delta*) after the 60-s run-in, as analyze_trial reads them."""
    f = r["frame"]
    part = f[f["t_s"] >= 60 - 1e-9]
    return (part["disturbance_radps"].to_numpy(), part["heading_error_deg"].to_numpy() * DEG,
            part["helm_cmd_rad"].to_numpy())

VARS = {"R6": dict(R=6)}
def run(args):
    sea, ship, op, dur, rem = args
    rs = simulate_many(op, ship, dur, range(20), rem, sea)
    truth = true_loop(rs[0]); res = {}
    for r in rs:
        i, e, d = signals(r)
        a = r["analysis"]; lp = a.loop_as_measured or a.loop
        wc0 = lp.crossover_rad_s if lp and np.isfinite(lp.crossover_rad_s) else a.omega_theta_c
        ld0 = lp.helmsman_lead_deg if lp and np.isfinite(lp.helmsman_lead_deg) else 30.0
        for name, kw in VARS.items():
            out = lpm_loop(i, e, d, 0.05, r["ship"], wc0, ld0, **kw)
            res.setdefault(name, []).append(out)
    return args, truth, res
if __name__ == "__main__":
    seas = ["heavy", "heavy-120", str(__import__("pathlib").Path(__file__).with_name("resonant_sea.toml"))]
    dur = float(sys.argv[2]) if len(sys.argv) > 2 else 600.0
    jobs = list(itertools.product(seas, ["A10-10", "E10-10"], ["mcruer", "pid"], [dur], [float(sys.argv[1])]))
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        for args, truth, res in pool.map(run, jobs):
            line = f"{args[0].split('/')[-1][:9]:9s} {args[1]} {args[2]:6s} "
            for name, outs in res.items():
                ok = [o for o in outs if o is not None and o[1] is not None]
                if not ok: line += f"| {name} none "; continue
                v = np.array([o[0] for o in ok]); ci = np.array([o[1] for o in ok])
                tr = np.array(truth)
                cov = np.mean((ci[:, :, 0] <= tr) & (tr <= ci[:, :, 1]), axis=0)
                hw = np.median((ci[:, :, 1] - ci[:, :, 0]) / 2, axis=0)
                sd = v.std(axis=0, ddof=1)
                F = np.array([o[2] for o in ok]); bad = np.abs(v[:,1]-tr[1]) > 3*np.maximum(sd[1], 1)
                line += f"F med {np.median(F):7.1f} min {F.min():6.1f} F(bad) {np.round(F[bad],1).tolist()[:5]} "
                line += (f"| {name} n{len(ok):2d} b{100*(v[:,0].mean()/tr[0]-1):+5.1f}% {v[:,1].mean()-tr[1]:+5.1f} "
                         f"sd{sd[1]:4.1f} cov{cov[0]:.2f}/{cov[1]:.2f} hw/sd{hw[1]/sd[1]:4.1f} ")
            print(line, flush=True)
