"""Table of tests/measurements/identification_accuracy.py's output: per case the
trials reported (not withheld) out of 20, the mean bias of crossover (%), margin and
lead (deg) with the margin's standard error, the intervals' coverage, and the margin
interval's median half-width over the seed-to-seed sd; then the worst figures over the
cases with at least 10 trials reported."""
import json
import sys

import numpy as np

res = json.load(open(sys.argv[1]))
print(f"{'variant':8s} {'sea':10s} {'ship':7s} {'op':6s} {'min':>3s} {'rem':>3s} {'n':>3s} "
      f"{'wc bias%':>8s} {'pm bias+-se':>12s} {'ld bias':>7s} {'cov wc/pm/ld':>14s} "
      f"{'hw/sd pm':>8s}")
rows = []
for c in res:
    sea, ship, op, dur, variant, rem = c["case"]
    wc0, pm0, ld0 = c["truth"]
    t = [x for x in c["trials"] if x["wc"] is not None and np.isfinite(x["wc"])]
    head = f"{variant[:8]:8s} {sea.split('/')[-1][:10]:10s} {ship:7s} {op:6s} {dur / 60:3.0f} {rem:3.0f}"
    if len(t) < 2:
        print(head, f"{len(t):3d}  (too few reported)")
        continue
    wc, pm, ld = (np.array([x[k] for x in t]) for k in ("wc", "pm", "lead"))

    def cov(key, v0):
        return np.mean([x[key] is not None and x[key][0] <= v0 <= x[key][1] for x in t])

    hw = np.median([(x["pm_ci"][1] - x["pm_ci"][0]) / 2 for x in t if x["pm_ci"] is not None])
    sd = np.std(pm, ddof=1)
    row = (100 * (wc.mean() / wc0 - 1), pm.mean() - pm0, ld.mean() - ld0, cov("wc_ci", wc0),
           cov("pm_ci", pm0), cov("lead_ci", ld0), hw / sd if sd > 0 else np.inf)
    print(head, f"{len(t):3d} {row[0]:8.2f} {row[1]:6.2f}+-{sd / np.sqrt(len(t)):4.2f} {row[2]:7.2f} "
          f"{row[3]:4.2f}/{row[4]:4.2f}/{row[5]:4.2f} {row[6]:8.2f}")
    if len(t) >= 10:
        rows.append(row)
a = np.array(rows)
print(f"over {len(a)} cases with >= 10 reported: max |bias| wc {np.abs(a[:, 0]).max():.2f} %, "
      f"pm {np.abs(a[:, 1]).max():.2f} deg, lead {np.abs(a[:, 2]).max():.2f} deg; coverage pm "
      f"{a[:, 4].min():.2f}-{a[:, 4].max():.2f}, wc {a[:, 3].min():.2f}-{a[:, 3].max():.2f}; "
      f"hw/sd pm median {np.median(a[:, 6]):.2f}, max {a[:, 6].max():.2f}")
