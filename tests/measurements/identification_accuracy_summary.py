"""Markdown summary of tests/measurements/identification_accuracy.py's output, per
variant, sea and remnant over the ships, operator forms and lengths (the table of
docs/analysis.md): trials reported, the largest mean bias of crossover, margin and lead
(the margin's with its standard error), the range of the margin and crossover
intervals' coverage per case and pooled over the row's reported trials (with 20 seeds a
case's coverage can only be 0.90, 0.95 or 1.00, so the pooled figure is the one to hold
against a 90-98 % target), and the median margin half-width over the seed-to-seed sd; cases
with fewer than 10 trials reported count in 'reported' only.

``identification_accuracy_summary.py OUT.json [FLAG]``: with a flag code (e.g.
``crossover_imprecise``) each row is split into the reported trials that carry it and
those that do not ("default, FLAG" / "default, no FLAG"); split rows count cases with at
least 2 reported trials."""
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from identification_accuracy_report import case_stats  # noqa: E402

SPLIT = sys.argv[2] if len(sys.argv) > 2 else None


def _parts(c: dict):
    """(variant label, case) pairs: the case itself, or its trials split by SPLIT."""
    variant = c["case"][4]
    if SPLIT is None:
        return [(variant, c)]
    reported = [x for x in c["trials"] if x["wc"] is not None]
    return [(f"{variant}, {'' if has else 'no '}{SPLIT}",
             {**c, "trials": [x for x in reported if (SPLIT in x["flags"]) == has]})
            for has in (True, False)]


groups = defaultdict(list)
for whole in json.load(open(sys.argv[1])):
    sea, ship, op, dur, _, rem = whole["case"]
    for variant, c in _parts(whole):
        row = {**case_stats(c), "of": len(whole["trials"])}
        if row["n"] < (2 if SPLIT else 10):
            row = {"n": row["n"], "of": row["of"]}
        groups[(variant, sea.split("/")[-1].replace(".toml", ""), rem)].append(row)
print("| estimator | sea | remnant | reported | crossover bias, largest | margin bias, largest (+- se) | lead bias, largest | margin / crossover coverage | pooled | margin half-width / seed sd, median (max) |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for (variant, sea, rem), rows in groups.items():
    ok = [r for r in rows if "pm" in r]
    rep = f"{sum(r['n'] for r in rows)} of {sum(r['of'] for r in rows)}"
    if not ok:
        print(f"| {variant} | {sea} | {rem:g} deg | {rep} | - | - | - | - | - | - |")
        continue
    w = max(ok, key=lambda r: abs(r["wc"]))
    p = max(ok, key=lambda r: abs(r["pm"]))
    lead = max(ok, key=lambda r: abs(r["ld"]))
    print(f"| {variant} | {sea} | {rem:g} deg | {rep} | {w['wc']:+.1f} % | {p['pm']:+.2f} (+-{p['se']:.2f}) deg "
          f"| {lead['ld']:+.2f} deg | {min(r['cov_pm'] for r in ok):.2f}-{max(r['cov_pm'] for r in ok):.2f} / "
          f"{min(r['cov_wc'] for r in ok):.2f}-{max(r['cov_wc'] for r in ok):.2f} | "
          f"{sum(r['hits_pm'] for r in ok) / sum(r['n'] for r in ok):.3f} / "
          f"{sum(r['hits_wc'] for r in ok) / sum(r['n'] for r in ok):.3f} | "
          f"{np.median([r['hw'] for r in ok]):.1f} ({max(r['hw'] for r in ok):.1f}) |")
