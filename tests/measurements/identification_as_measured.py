"""What the estimator measured in every trial of tests/measurements/identification_accuracy.py's
output, withheld or not (``loop_as_measured`` of a withheld trial), against the truth: per
case, the reported, the withheld and all trials' median crossover error (%) and median and
mean margin error (deg, the mean with its standard error). A bias shared by the withheld
trials is the estimator's in that regime; one in the reported trials alone is a selection
by the withholding rules (docs/analysis.md, "The second held-out set over 100 seeds").

``python measurements/identification_as_measured.py OUT.json``"""
import json
import sys

import numpy as np


def errors(trials, truth):
    """(n, median crossover error %, median and mean margin error deg, se of the mean)
    over the trials whose estimate crossed at all."""
    wc0, pm0 = truth[0], truth[1]
    pairs = [(t["wc_measured"], t["pm_measured"]) for t in trials
             if t["wc_measured"] is not None and t["pm_measured"] is not None
             and np.isfinite(t["wc_measured"]) and np.isfinite(t["pm_measured"])]
    if not pairs:
        return len(pairs), np.nan, np.nan, np.nan, np.nan
    wc, pm = (np.array(x) for x in zip(*pairs))
    se = pm.std(ddof=1) / np.sqrt(pm.size) if pm.size > 1 else np.nan
    return pm.size, 100 * (np.median(wc) / wc0 - 1), np.median(pm) - pm0, pm.mean() - pm0, se


print("| sea | ship | form | min | remnant | trials | reported: n, crossover, margin median / mean (se) "
      "| withheld: n, crossover, margin median / mean (se) | all |")
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for c in json.load(open(sys.argv[1])):
    sea, ship, op, dur, _, rem = c["case"]
    cells = []
    for part in ([t for t in c["trials"] if not t["withheld"]],
                 [t for t in c["trials"] if t["withheld"]], c["trials"]):
        n, w, med, mean, se = errors(part, c["truth"])
        cells.append(f"{n}, {w:+.1f} %, {med:+.1f} / {mean:+.1f} ({se:.1f})" if n else "0")
    print(f"| {sea.split('/')[-1].replace('.toml', '')} | {ship} | {op} | {dur / 60:g} | {rem:g} "
          f"| {len(c['trials'])} | " + " | ".join(cells) + " |")
