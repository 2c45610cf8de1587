"""Measurement, not a test (issue 36 item 5): leave-one-ship-out predictions of planted
virtual participants (sim.population, linear style) against the truth of their planted
operator, over seas x ship families. Run from tests/ with the venv's python::

    python measurements/prediction_accuracy.py OUT.json [SEAS] [FAMILIES] [N] [SEED]

SEAS: comma-separated (default ``SEAS``); FAMILIES: comma-separated keys of ``FAMILIES``;
N participants (default 8) of population SEED (default 2026). Prints one markdown row
per case: predictions made, and among the unflagged ones (none of ``UNSURE``), the
largest errors, how many lie within issue 36's targets and the coverage of the truth by
the 95 % intervals; the rms target is judged where the outcome is certain (not
``outcome_uncertain``, ``remnant_uncertain``) and the truth keeps control (P(lost) < 0.5). Then the counts of
predictions flagged, and the coverage over every prediction made."""
import itertools
import json
import multiprocessing
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parents[1]))

SEAS = ["heavy", "heavy-120", str(Path(__file__).with_name("resonant_sea.toml"))]
FAMILIES = {"L/V 10": ["A10-4", "E10-5", "A10-20", "E10-15", "E10-20"],
            "L/V 25": ["E25-5", "E25-10", "E25-15", "E25-20", "E25-25"],
            "mixed": ["D25-10", "D10-5", "D10-10", "D5-5", "D10-25"]}


def case(args):
    from planted_participants import loso, people_of, planted_trials, sea_of, ships_of
    sea_name, family, n, seed = args
    sea, ships = sea_of(sea_name), ships_of(FAMILIES[family])
    people = people_of(n, seed)
    ev = planted_trials(people, ships, sea, duration_s=1200.0 if family == "L/V 25" else 600.0)
    rows = loso(ev, people, sea)
    for r in rows:
        r.pop("reason", None) if r["predictable"] else None
    return {"sea": Path(sea_name).stem, "family": family, "rows": rows}


def errors(row):
    p, t = row["prediction"], row["truth"]
    return {"crossover_rad_s": 100 * (p["crossover_rad_s"][0] / t["crossover_rad_s"] - 1),
            "phase_margin_deg": p["phase_margin_deg"][0] - t["phase_margin_deg"],
            "helmsman_lead_deg": p["helmsman_lead_deg"][0] - t["helmsman_lead_deg"],
            "rms_heading_deg": 100 * (p["rms_heading_deg"][0] / t["rms_heading_deg"] - 1)}


TARGETS = {"crossover_rad_s": 10.0, "phase_margin_deg": 5.0, "helmsman_lead_deg": 5.0,
           "rms_heading_deg": 20.0}


def covered(row, name):
    _, lo, hi = row["prediction"][name]
    return lo <= row["truth"][name] <= hi


UNSURE = ("need_extrapolated", "lead_beyond_shown", "margin_not_shown", "prediction_imprecise")


def summary_line(res) -> str:
    rows = res["rows"]
    made = [r for r in rows if r["predictable"]]
    inside = [r for r in made if not set(UNSURE) & set(r["flags"])]
    cells = []
    for name, target in TARGETS.items():
        use = [r for r in inside if name != "rms_heading_deg" or (
            r["truth"]["p_lost"] < 0.5 and not {"outcome_uncertain", "remnant_uncertain"}
            & set(r["flags"]))]
        if not use:
            cells.append("-")
            continue
        e = [abs(errors(r)[name]) for r in use]
        within = sum(x <= target for x in e)
        cov = sum(covered(r, name) for r in use) / len(use)
        cells.append(f"{max(e):.1f} ({within}/{len(use)}; cov {cov:.2f})")
    flagged = len(made) - len(inside)
    cov_all = (sum(covered(r, n) for r in made for n in ("crossover_rad_s", "phase_margin_deg",
                                                          "helmsman_lead_deg"))
               / (3 * len(made))) if made else float("nan")
    return (f"| {res['sea']} | {res['family']} | {len(made)} of {len(rows)} | {len(inside)} | "
            + " | ".join(cells) + f" | {flagged} | {cov_all:.2f} |")


if __name__ == "__main__":
    seas = sys.argv[2].split(",") if len(sys.argv) > 2 else SEAS
    fams = sys.argv[3].split(",") if len(sys.argv) > 3 else list(FAMILIES)
    n = int(sys.argv[4]) if len(sys.argv) > 4 else 8
    seed = int(sys.argv[5]) if len(sys.argv) > 5 else 2026
    jobs = list(itertools.product(seas, fams, [n], [seed]))
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        res = list(pool.map(case, jobs))
    with open(sys.argv[1], "w") as f:
        json.dump(res, f)
    print("| sea | ships | predicted | unflagged | crossover, largest % (within 10 %; coverage) | "
          "margin, largest deg (within 5) | lead, largest deg (within 5) | rms heading, largest "
          "% (within 20 %, kept control) | flagged | loop coverage, all predicted |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in res:
        print(summary_line(r))
    counts = {}
    for r in res:
        for row in r["rows"]:
            for f in row.get("flags", []):
                counts[f] = counts.get(f, 0) + 1
    print("flags over all predictions:", counts)
