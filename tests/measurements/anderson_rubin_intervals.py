"""Measurement, not a test, and not shipped: the phase margin's interval from the
Anderson-Rubin confidence set of the local model (analysis.helmsman.local_loop) against
the delta-method interval reported, on the trials of identification_accuracy.py.

Why. Where the helmsman's remnant moves the helm more than the disturbance does at the
crossover, the instrumental estimate leans toward least squares, which reads L = -1 and a
margin of 0 (docs/analysis.md, "The bias is the estimator's"); the delta-method interval
is centred on that biased point. The Anderson-Rubin set is the set of local models g that
the instruments do not reject::

    AR(g) = [u^H P_Z u / 2k] / [u^H M u / 2(n - q - k)],   u = D - X g,

with the leakage terms T partialled out (q of them), k = 3 complex coefficients of G_H,
P_Z the projection on the instruments and M on what is left. Under the model AR(g0) is
F(2k, 2(n - q - k)) whatever the instrument's strength. The set {AR <= f} is an
ellipsoid when H = X^H (P_Z - c M) X (c = f k / (n - q - k)) is positive definite and
unbounded otherwise; it is not centred on the IV estimate but stretches away from least
squares where the instrument is weak. The margin's interval is the range of the margin
over the ellipsoid's surface (600 random directions and the two of the linearised
extremes); unbounded when a point of it loses the crossing.

Two levels are measured: ``valid``, f the 95 % point of F(2k, .), a projection of the
joint set and so conservative (about 1.8 times the delta-method width where the
instrument is strong); and ``scalar``, f = chi2_1(0.95) / 2k, which equals the
delta-method width where the instrument is strong and has no coverage guarantee.

``python measurements/anderson_rubin_intervals.py OUT.json SEA SHIPS REMNANT FIRST-LAST``
(ships comma-separated), then it prints, per case: trials, the shipped interval's
reported count and margin coverage, and per level the bounded count, coverage over the
bounded, and the median half-width over the seed-to-seed sd of the shipped estimate."""
import itertools
import json
import multiprocessing
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from scipy.stats import chi2
from scipy.stats import f as f_dist

sys.path.insert(0, str(Path(__file__).parents[1]))

OPS = ["mcruer", "pid"]
DURS = [600.0, 1200.0]
SAMPLES = 600


def margin_ranges(I, E, D, kc, R, dw, ship, g, base, levels):
    """{level: (lo, hi) or None (unbounded)} of the margin over the AR set of the local
    quadratic on the window at ``kc`` (``g`` its IV estimate, ``base`` its measures)."""
    import shiphandling.analysis.helmsman.local_loop as ll
    _, lo, hi, X, Z, T = ll._design(I, E, kc, R)
    k = ll.G_ORDER + 1
    Q, _ = np.linalg.qr(T)
    res = lambda A: A - Q @ (Q.conj().T @ A)          # noqa: E731
    X1, Z1, D1 = res(X[:, :k]), res(Z[:, :k]), res(D[lo:hi])
    Qz, _ = np.linalg.qr(Z1)
    n, q = hi - lo, T.shape[1]
    P = Qz @ Qz.conj().T
    M = np.eye(n) - Q @ Q.conj().T - P
    rng = np.random.default_rng(0)
    out = {}
    for name, f in levels.items():
        c = f * k / (n - q - k)
        A = P - c * M
        H = X1.conj().T @ A @ X1
        b = X1.conj().T @ A @ D1
        d = float((D1.conj() @ A @ D1).real)
        Hr = 2 * ll._real_covariance((H + H.conj().T) / 2)    # g^H H g in (Re, Im)
        if np.linalg.eigvalsh(Hr).min() <= 0:
            out[name] = None
            continue
        gc = np.linalg.solve(H, b)
        rho = float((b.conj() @ gc).real) - d
        xc = np.empty(2 * k)
        xc[0::2], xc[1::2] = gc.real, gc.imag
        L = np.linalg.cholesky(Hr)
        v = rng.standard_normal((SAMPLES, 2 * k))
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        pts = xc + np.sqrt(max(rho, 0.0)) * np.linalg.solve(L.T, v.T).T
        J = ll._jacobian(g, kc, R, dw, ship, base)
        if J is not None:
            j = J[1]
            u = np.linalg.solve(Hr, j)
            u *= np.sqrt(max(rho, 0.0) / max(float(j @ u), 1e-300))
            pts = np.vstack([pts, xc + u, xc - u])
        margins = []
        for x in pts:
            m = ll._measures(x[0::2] + 1j * x[1::2], kc, R, dw, ship, np.radians(base[2]))
            if m is None:
                break
            margins.append(m[2])
        out[name] = None if len(margins) < len(pts) else (min(margins), max(margins))
    return out


def case(args):
    from synthetic_operators import simulate_many

    import shiphandling.analysis.helmsman.local_loop as ll
    import shiphandling.analysis.helmsman.trial as trial_module
    from test_identification_quality import _true_loop as true_loop
    sea, ship_name, op, dur, remnant, seeds = args
    fits, ranges = [], []
    fit, local = ll._iv_fit, trial_module.local_loop

    def spy_fit(I, E, D, kc, R, **kw):
        out = fit(I, E, D, kc, R, **kw)
        if not kw:
            fits.append((I, E, D, out[0], R))
        return out

    def spy_local(i, e, d, dt, ship, *a, **kw):
        fits.clear()
        est = local(i, e, d, dt, ship, *a, **kw)
        if est is None or not fits:
            ranges.append(None)
            return est
        I, E, D, kc, R = fits[-1]
        n = min(len(i), len(e), len(d))
        dw = 2 * np.pi / (n * dt)
        g = fit(I, E, D, kc, R)[1]                          # the quadratic's own measures
        m0 = ll._measures(g, kc, R, dw, ship, np.radians(est.helmsman_lead_deg))
        if m0 is None:
            ranges.append(None)
            return est
        base = np.array(m0[1:])
        k, dof = ll.G_ORDER + 1, 2 * (2 * R + 1 - (ll.LEAKAGE_ORDER + 1) - (ll.G_ORDER + 1))
        levels = {"valid": float(f_dist.ppf(0.95, 2 * k, dof)),
                  "scalar": float(chi2.ppf(0.95, 1)) / (2 * k)}
        try:
            ranges.append(margin_ranges(I, E, D, kc, R, dw, ship, g, base, levels))
        except np.linalg.LinAlgError:
            ranges.append(None)
        return est
    ll._iv_fit, trial_module.local_loop = spy_fit, spy_local
    rs = simulate_many(op, ship_name, dur, seeds, remnant, sea)
    truth = true_loop(rs[0])
    out = []
    for r, rg in zip(rs, ranges):
        a = r["analysis"]
        d = a.loop.to_dict() if a.loop else {}
        out.append({"withheld": bool(a.withheld), "pm": d.get("phase_margin_deg"),
                    "pm_ci": d.get("phase_margin_ci_deg"), "ar": rg})
    return {"case": [sea, ship_name, op, dur, remnant], "truth": truth, "trials": out}


def summary(res):
    print("| sea | ship | form | min | trials | shipped: reported, coverage | valid AR: bounded, "
          "coverage, half-width/sd | scalar AR: bounded, coverage, half-width/sd |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for c in res:
        pm0 = c["truth"][1]
        t = c["trials"]
        rep = [x for x in t if not x["withheld"] and x["pm_ci"] and None not in x["pm_ci"]]
        sd = np.std([x["pm"] for x in rep], ddof=1) if len(rep) > 2 else np.nan
        cov = np.mean([x["pm_ci"][0] <= pm0 <= x["pm_ci"][1] for x in rep]) if rep else np.nan
        cells = [f"{len(rep)}, {cov:.2f}"]
        for level in ("valid", "scalar"):
            b = [x["ar"][level] for x in t if x["ar"] and x["ar"].get(level)]
            cv = np.mean([lo <= pm0 <= hi for lo, hi in b]) if b else np.nan
            hw = np.median([(hi - lo) / 2 for lo, hi in b]) / sd if b else np.nan
            cells.append(f"{len(b)}, {cv:.2f}, {hw:.1f}")
        sea, ship, op, dur, _ = c["case"]
        print(f"| {Path(sea).stem} | {ship} | {op} | {dur / 60:g} | {len(t)} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    if len(sys.argv) == 2:
        summary(json.load(open(sys.argv[1])))
        sys.exit()
    out, sea, ships, remnant, seeds = sys.argv[1:6]
    first, last = (int(x) for x in seeds.split("-"))
    chunks = [range(a, min(a + 20, last + 1)) for a in range(first, last + 1, 20)]
    jobs = list(itertools.product([sea], ships.split(","), OPS, DURS, [float(remnant)], chunks))
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        parts = list(pool.map(case, jobs))
    merged = {}
    for p in parts:
        key = json.dumps(p["case"])
        merged.setdefault(key, {**p, "trials": []})["trials"] += p["trials"]
    res = list(merged.values())
    json.dump(res, open(out, "w"))
    summary(res)
