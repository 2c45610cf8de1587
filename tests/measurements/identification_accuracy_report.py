import json, sys, numpy as np
res = json.load(open(sys.argv[1]))
print(f"{'sea':10s} {'ship':7s} {'op':6s} {'min':>4s} {'n':>3s} {'wc bias%':>8s} {'pm bias':>8s} {'ld bias':>8s} {'cov wc/pm/ld':>14s} {'width/spread pm':>15s} {'seg':>5s}")
allrows=[]
for c in res:
    sea, ship, op, dur, variant = c["case"]; wc0, pm0, ld0 = c["truth"]
    t = [x for x in c["trials"] if x["wc"] is not None and np.isfinite(x["wc"])]
    if not t: print(sea, ship, op, dur, "none"); continue
    wc = np.array([x["wc"] for x in t]); pm = np.array([x["pm"] for x in t]); ld = np.array([x["lead"] for x in t])
    def cov(key, v0):
        ok=[x[key] is not None and x[key][0] <= v0 <= x[key][1] for x in t]; return np.mean(ok)
    def width(key):
        return np.median([x[key][1]-x[key][0] for x in t if x[key] is not None])
    sp = np.std(pm, ddof=1)
    print(f"{variant[:10]:10s} {sea.split('/')[-1][:10]:10s} {ship:7s} {op:6s} {dur/60:4.0f} {len(t):3d} {100*(wc.mean()/wc0-1):8.2f} {pm.mean()-pm0:8.2f} {ld.mean()-ld0:8.2f} "
          f"{cov('wc_ci',wc0):4.2f}/{cov('pm_ci',pm0):4.2f}/{cov('lead_ci',ld0):4.2f} {width('pm_ci')/sp:15.2f} {np.median([x['segment_s'] or 0 for x in t]):5.0f}  withheld {sum(x['withheld'] for x in c['trials'])}")
    allrows.append((100*(wc.mean()/wc0-1), pm.mean()-pm0, ld.mean()-ld0))
a=np.array(allrows); print("max |bias| wc % / pm / lead:", np.abs(a).max(axis=0).round(2))
