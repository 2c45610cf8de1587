"""Table of tests/measurements/identification_accuracy.py's output: per case the
trials reported (not withheld) out of 20, the mean bias of crossover (%), margin and
lead (deg) with the margin's standard error, the intervals' coverage, and the margin
interval's median half-width over the seed-to-seed sd; then the worst figures over the
cases with at least 10 trials reported. ``case_stats`` is shared with
identification_accuracy_summary.py."""
import json
import sys

import numpy as np


def case_stats(c: dict) -> dict:
    """n (reported), of (trials); with at least 2 reported also wc (crossover bias %),
    pm, ld (margin and lead bias deg), se (the margin bias's standard error), cov_wc,
    cov_pm, cov_ld (coverage), hits_wc, hits_pm (trials whose interval holds the truth,
    for coverage pooled over cases) and hw (median margin half-width / seed sd)."""
    wc0, pm0, ld0 = c["truth"]
    t = [x for x in c["trials"] if x["wc"] is not None and np.isfinite(x["wc"])]
    out = {"n": len(t), "of": len(c["trials"])}
    if len(t) < 2:
        return out
    wc, pm, ld = (np.array([x[k] for x in t]) for k in ("wc", "pm", "lead"))

    def hits(key, v0):
        return int(sum(x[key] is not None and x[key][0] <= v0 <= x[key][1] for x in t))

    def cov(key, v0):
        return hits(key, v0) / len(t)

    sd = pm.std(ddof=1)
    hw = np.median([(x["pm_ci"][1] - x["pm_ci"][0]) / 2 for x in t if x["pm_ci"] is not None])
    out.update(wc=100 * (wc.mean() / wc0 - 1), pm=pm.mean() - pm0, se=sd / np.sqrt(len(t)),
               ld=ld.mean() - ld0, cov_wc=cov("wc_ci", wc0), cov_pm=cov("pm_ci", pm0),
               cov_ld=cov("lead_ci", ld0), hits_wc=hits("wc_ci", wc0), hits_pm=hits("pm_ci", pm0),
               hw=hw / sd if sd > 0 else np.inf)
    return out


if __name__ == "__main__":
    res = json.load(open(sys.argv[1]))
    print(f"{'variant':8s} {'sea':10s} {'ship':7s} {'op':6s} {'min':>3s} {'rem':>3s} {'n':>3s} "
          f"{'wc bias%':>8s} {'pm bias+-se':>12s} {'ld bias':>7s} {'cov wc/pm/ld':>14s} "
          f"{'hw/sd pm':>8s}")
    rows = []
    for c in res:
        sea, ship, op, dur, variant, rem = c["case"]
        s = case_stats(c)
        head = (f"{variant[:8]:8s} {sea.split('/')[-1][:10]:10s} {ship:7s} {op:6s} "
                f"{dur / 60:3.0f} {rem:3.0f}")
        if "pm" not in s:
            print(head, f"{s['n']:3d}  (too few reported)")
            continue
        print(head, f"{s['n']:3d} {s['wc']:8.2f} {s['pm']:6.2f}+-{s['se']:4.2f} {s['ld']:7.2f} "
              f"{s['cov_wc']:4.2f}/{s['cov_pm']:4.2f}/{s['cov_ld']:4.2f} {s['hw']:8.2f}")
        if s["n"] >= 10:
            rows.append(s)
    print(f"over {len(rows)} cases with >= 10 reported: max |bias| wc "
          f"{max(abs(r['wc']) for r in rows):.2f} %, pm {max(abs(r['pm']) for r in rows):.2f} deg, "
          f"lead {max(abs(r['ld']) for r in rows):.2f} deg; coverage pm "
          f"{min(r['cov_pm'] for r in rows):.2f}-{max(r['cov_pm'] for r in rows):.2f}, wc "
          f"{min(r['cov_wc'] for r in rows):.2f}-{max(r['cov_wc'] for r in rows):.2f}; hw/sd pm "
          f"median {np.median([r['hw'] for r in rows]):.2f}, max {max(r['hw'] for r in rows):.2f}")
