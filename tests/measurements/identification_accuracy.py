"""Measurement, not a test (issue 32 items 3-4): bias, coverage and width of the
crossover, margin and lead intervals of ``analyze`` over 3 disturbance spectra x 2 ships
x 2 operator forms x 2 lengths x 20 seeds, on the batched core. Run from tests/ with the
venv's python::

    python measurements/identification_accuracy.py OUT.json [VARIANTS] [REMNANTS]
    python measurements/identification_accuracy_report.py OUT.json

VARIANTS: comma-separated keys of ``VARIANTS`` (default ``default``); REMNANTS:
comma-separated remnant rms in deg (default ``0``); optional SEAS and SHIPS after them,
comma-separated (default ``SEAS``, ``SHIPS``), then SEEDS as ``FIRST-LAST`` (default
``0-19``; the cases of one seed share its disturbance and remnant, so a bias repeated
across a row's cases is weaker evidence than its standard errors say, and another seed
range is the check: docs/analysis.md, "The second held-out set over 100 seeds"). Each
trial also records what the estimator measured whether or not the trial was withheld
(``wc_measured``, ``pm_measured``: ``loop_as_measured`` of a withheld one), which
``identification_as_measured.py OUT.json`` sets against the truth. About
4 CPU-min per variant and remnant at 20 seeds. The third spectrum is
``measurements/resonant_sea.toml``, a narrow swell;
heavy-120 is broadband in the helmsman's band."""
import itertools
import json
import multiprocessing
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[1]))
from synthetic_operators import simulate_many  # noqa: E402
from test_identification_quality import _true_loop as true_loop  # noqa: E402

SEAS = ["heavy", "heavy-120", str(Path(__file__).with_name("resonant_sea.toml"))]
SHIPS = ["A10-10", "E10-10"]
OPS = ["mcruer", "pid"]
DURS = [600.0, 1200.0]

VARIANTS = {"default": {}, "band": {"loop_estimator": "band"},
            "multitaper": {"method": "multitaper"}}


def case(args):
    from synthetic_operators import trial_spec

    from shiphandling.analysis.helmsman.trial import AnalysisOptions, analyze_trial
    from shiphandling.shipdata.ships import load_ship
    sea, ship, op, dur, variant, remnant, seeds = args
    rs = simulate_many(op, ship, dur, seeds, remnant, sea)
    wc, pm, lead = true_loop(rs[0])
    out = []
    for seed, r in zip(seeds, rs):
        a = r["analysis"]
        if VARIANTS[variant]:
            spec = trial_spec(op, load_ship(ship), dur, seed, sea)
            a = analyze_trial(r["frame"], spec, {"status": "complete"},
                              options=AnalysisOptions(**VARIANTS[variant]))
        d = a.loop.to_dict() if a.loop else {}
        measured = a.loop_as_measured if a.withheld else a.loop      # withheld or not
        m = measured.to_dict() if measured else {}
        out.append({"flags": list(a.flags), "withheld": bool(a.withheld),
                    "wc": d.get("crossover_rad_s"), "pm": d.get("phase_margin_deg"),
                    "lead": d.get("helmsman_lead_deg"), "wc_ci": d.get("crossover_ci_rad_s"),
                    "pm_ci": d.get("phase_margin_ci_deg"), "lead_ci": d.get("helmsman_lead_ci_deg"),
                    "segment_s": (a.df.to_dict().get("segment_s") if a.df else None),
                    "slope": d.get("loop_slope"), "wc_measured": m.get("crossover_rad_s"),
                    "pm_measured": m.get("phase_margin_deg")})
    return {"case": args[:6], "seeds": [seeds.start, seeds.stop - 1], "truth": (wc, pm, lead),
            "trials": out}


if __name__ == "__main__":
    variants = sys.argv[2].split(",") if len(sys.argv) > 2 else ["default"]
    remnants = [float(x) for x in sys.argv[3].split(",")] if len(sys.argv) > 3 else [0.0]
    seas = sys.argv[4].split(",") if len(sys.argv) > 4 else SEAS
    ships = sys.argv[5].split(",") if len(sys.argv) > 5 else SHIPS
    first, last = (int(x) for x in sys.argv[6].split("-")) if len(sys.argv) > 6 else (0, 19)
    seeds = [range(a, min(a + 20, last + 1)) for a in range(first, last + 1, 20)]
    jobs = list(itertools.product(seas, ships, OPS, DURS, variants, remnants, seeds))
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        chunks = list(pool.map(case, jobs))
    res = {}                       # a case's chunks of 20 seeds as one case
    for c in chunks:
        key = json.dumps(c["case"])
        if key in res:
            res[key]["trials"] += c["trials"]
            res[key]["seeds"][1] = c["seeds"][1]
        else:
            res[key] = c
    res = list(res.values())
    with open(sys.argv[1] if len(sys.argv) > 1 else "identification_accuracy.json", "w") as f:
        json.dump(res, f)
