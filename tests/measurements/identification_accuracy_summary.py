"""Markdown summary of tests/measurements/identification_accuracy.py's output, per
variant, sea and remnant over the ships, operator forms and lengths (the table of
docs/analysis.md): trials reported, the largest mean bias of crossover, margin and lead
(the margin's with its standard error), the range of the margin and crossover
intervals' coverage, and the median margin half-width over the seed-to-seed sd; cases
with fewer than 10 trials reported count in 'reported' only."""
import json
import sys
from collections import defaultdict

import numpy as np

groups = defaultdict(list)
for c in json.load(open(sys.argv[1])):
    sea, ship, op, dur, variant, rem = c["case"]
    wc0, pm0, ld0 = c["truth"]
    t = [x for x in c["trials"] if x["wc"] is not None and np.isfinite(x["wc"])]
    row = {"n": len(t), "of": len(c["trials"])}
    if len(t) >= 10:
        wc, pm, ld = (np.array([x[k] for x in t]) for k in ("wc", "pm", "lead"))
        sd = pm.std(ddof=1)
        row.update(wc=100 * (wc.mean() / wc0 - 1), pm=pm.mean() - pm0, se=sd / np.sqrt(len(t)),
                   ld=ld.mean() - ld0,
                   cov_pm=np.mean([x["pm_ci"][0] <= pm0 <= x["pm_ci"][1] for x in t]),
                   cov_wc=np.mean([x["wc_ci"][0] <= wc0 <= x["wc_ci"][1] for x in t]),
                   hw=np.median([(x["pm_ci"][1] - x["pm_ci"][0]) / 2 for x in t]) / sd)
    groups[(variant, sea.split("/")[-1].replace(".toml", ""), rem)].append(row)
print("| estimator | sea | remnant | reported | crossover bias, largest | margin bias, largest (+- se) | lead bias, largest | margin / crossover coverage | margin half-width / seed sd, median (max) |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for (variant, sea, rem), rows in groups.items():
    ok = [r for r in rows if "pm" in r]
    rep = f"{sum(r['n'] for r in rows)} of {sum(r['of'] for r in rows)}"
    if not ok:
        print(f"| {variant} | {sea} | {rem:g} deg | {rep} | - | - | - | - | - |")
        continue
    w = max(ok, key=lambda r: abs(r["wc"]))
    p = max(ok, key=lambda r: abs(r["pm"]))
    lead = max(ok, key=lambda r: abs(r["ld"]))
    print(f"| {variant} | {sea} | {rem:g} deg | {rep} | {w['wc']:+.1f} % | {p['pm']:+.2f} (+-{p['se']:.2f}) deg "
          f"| {lead['ld']:+.2f} deg | {min(r['cov_pm'] for r in ok):.2f}-{max(r['cov_pm'] for r in ok):.2f} / "
          f"{min(r['cov_wc'] for r in ok):.2f}-{max(r['cov_wc'] for r in ok):.2f} | "
          f"{np.median([r['hw'] for r in ok]):.1f} ({max(r['hw'] for r in ok):.1f}) |")
