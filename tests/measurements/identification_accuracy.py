"""Measurement, not a test (issue 32 items 3-4): bias, coverage and width of the
crossover, margin and lead intervals over 3 disturbance spectra x 2 ships x 2 operators
x 2 lengths x 20 seeds, on the batched core. Run from tests/ with the venv's python:
``python measurements/identification_accuracy.py OUT.json default,multitaper`` then
``python measurements/identification_accuracy_report.py OUT.json`` (about 10 CPU-min).
The third spectrum is ``measurements/resonant_sea.toml``, a narrow swell."""
import sys, json, itertools
from concurrent.futures import ProcessPoolExecutor
import multiprocessing
sys.path.insert(0, str(__import__("pathlib").Path(__file__).parents[1]))
from synthetic_operators import simulate_many
from test_identification_quality import _true_loop as true_loop

SEAS = ["heavy", "heavy-120", str(__import__("pathlib").Path(__file__).with_name("resonant_sea.toml"))]
SHIPS = ["A10-10", "E10-10"]
OPS = ["mcruer", "pid"]
DURS = [600.0, 1200.0]
SEEDS = range(20)

VARIANTS = {"default": {}, "multitaper": {"method": "multitaper"}}

def case(args):
    from synthetic_operators import trial_spec
    from shiphandling.analysis.helmsman.trial import analyze_trial, AnalysisOptions
    from shiphandling.shipdata.ships import load_ship
    sea, ship, op, dur, variant = args
    rs = simulate_many(op, ship, dur, SEEDS, 0.0, sea)
    wc, pm, lead = true_loop(rs[0])
    out = []
    for seed, r in zip(SEEDS, rs):
        a = r["analysis"]
        if VARIANTS[variant]:
            spec = trial_spec(op, load_ship(ship), dur, seed, sea)
            a = analyze_trial(r["frame"], spec, {"status": "complete"}, options=AnalysisOptions(**VARIANTS[variant]))
        lp = a.loop_as_measured or a.loop
        d = lp.to_dict() if lp else {}
        out.append({"flags": list(a.flags), "withheld": bool(a.withheld),
                    "wc": d.get("crossover_rad_s"), "pm": d.get("phase_margin_deg"), "lead": d.get("helmsman_lead_deg"),
                    "wc_ci": d.get("crossover_ci_rad_s"), "pm_ci": d.get("phase_margin_ci_deg"), "lead_ci": d.get("helmsman_lead_ci_deg"),
                    "segment_s": (a.df.to_dict().get("segment_s") if a.df else None)})
    return {"case": args, "truth": (wc, pm, lead), "trials": out}

if __name__ == "__main__":
    variants = sys.argv[2].split(",") if len(sys.argv) > 2 else ["default"]
    jobs = list(itertools.product(SEAS, SHIPS, OPS, DURS, variants))
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(2, mp_context=ctx) as pool:
        res = list(pool.map(case, jobs))
    json.dump(res, open(sys.argv[1] if len(sys.argv) > 1 else "/tmp/m32/res.json", "w"))
