"""Markdown summary of tests/measurements/identification_accuracy.py's output, per
variant, sea and remnant over the ships, operator forms and lengths (the table of
docs/analysis.md): trials reported, the largest mean bias of crossover, margin and lead
(the margin's with its standard error), the range of the margin and crossover
intervals' coverage per case and pooled over the row's reported trials (with 20 seeds a
case's coverage can only be 0.90, 0.95 or 1.00, so the pooled figure is the one to hold
against a 90-98 % target), and the median margin half-width over the seed-to-seed sd; cases
with fewer than 10 trials reported count in 'reported' only."""
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from identification_accuracy_report import case_stats  # noqa: E402

groups = defaultdict(list)
for c in json.load(open(sys.argv[1])):
    sea, ship, op, dur, variant, rem = c["case"]
    row = case_stats(c)
    if row["n"] < 10:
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
