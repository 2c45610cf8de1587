"""Measurement prototype (issue 32 items 3-4), not used by the analysis: crossover,
margin and lead from a local polynomial instrumental-variable model of G_H around the
crossover, with delta-method intervals. Over the full record's DFT lines j within +-R
of the crossover line, D_j = (g0 + g1 r + g2 r^2) E_j + (c0 + c1 r) with the
disturbance I_j as instrument (the closed-loop form of (2.6)); the crossing solves
|G(r) G_G G_S| = 1 on the local model, and the intervals come from the IV covariance of
g through the measures' Jacobian (Student t on the residual's degrees of freedom).

Measured with ``python measurements/local_polynomial_loop.py REMNANT_DEG`` from tests/
(10-minute trials, 20 seeds, 3 seas x 2 ships x McRuer and PID forms; 2026-12-23):

- no remnant: margin bias at most 0.8 deg (Welch: up to 8.6), crossover at most 2.2 %
  (Welch: 11 %);
- remnant 1 deg rms, shipped seas: margin bias within +-1.2 deg with 20-seed standard
  errors of 0.4-1.1 deg, coverage 0.95-1.00, half-width 1.8-4.1 x the seed spread;
- the resonant swell (measurements/resonant_sea.toml) with remnant: every estimator,
  Welch included, is 27-68 deg low and half the trials find no crossing; neither the
  first-stage F nor the i-e coherence at the crossover tells these trials from the
  heavy-120 ones that are identified, so an identifiability check is still missing.
"""
LAST_F = None
import numpy as np
from scipy.stats import t as t_dist
from shiphandling.sim.frequency import plant_response, plant_phase

def _fit(I, E, D, kc, R, order=2, transient=1):
    lo, hi = max(1, kc - R), kc + R + 1
    r = (np.arange(lo, hi) - kc) / R
    P = np.vander(r, order + 1, increasing=True)
    T = np.vander(r, transient + 1, increasing=True)
    X = np.hstack([E[lo:hi, None] * P, T]); Z = np.hstack([I[lo:hi, None] * P, T])
    A = Z.conj().T @ X
    g = np.linalg.solve(A, Z.conj().T @ D[lo:hi])
    eta = D[lo:hi] - X @ g
    dof = (hi - lo) - X.shape[1]
    s2 = np.sum(np.abs(eta) ** 2) / dof
    Ai = np.linalg.inv(A)
    C = s2 * Ai @ (Z.conj().T @ Z) @ Ai.conj().T
    # first stage: E on the instruments Z
    a1, *_ = np.linalg.lstsq(Z, E[lo:hi], rcond=None)
    res = E[lo:hi] - Z @ a1
    ss_res = np.sum(np.abs(res) ** 2); ss_tot = np.sum(np.abs(E[lo:hi] - E[lo:hi].mean()) ** 2)
    k = order + 1
    F = ((ss_tot - ss_res) / k) / (ss_res / dof) if ss_res > 0 else np.inf
    global LAST_F
    LAST_F = F
    return g[:order + 1], C[:order + 1, :order + 1], dof

def _measures(g, kc, R, dw, ship, lead_ref):
    rr = np.linspace(-1, 1, 401)
    w = dw * (kc + rr * R)
    G = np.polyval(g[::-1], rr)
    lm = np.log(np.abs(G * plant_response(ship, w)))
    idx = np.flatnonzero((lm[:-1] >= 0) & (lm[1:] < 0))
    if idx.size == 0:
        return None
    k = idx[np.argmin(np.abs(rr[idx]))]
    f = lm[k] / (lm[k] - lm[k + 1]); r0 = rr[k] + f * (rr[k + 1] - rr[k])
    wc = dw * (kc + r0 * R)
    Gc = np.polyval(g[::-1], r0)
    lead = np.angle(Gc)
    lead += 2 * np.pi * np.round((lead_ref - lead) / (2 * np.pi))
    pm = 180 + np.degrees(lead + plant_phase(ship, wc))
    return r0, wc, pm, np.degrees(lead)

def lpm_loop(i, e, d, dt, ship, wc0, lead0_deg, R=6, order=2, transient=1, conf=0.95):
    n = min(len(i), len(e), len(d))
    I, E, D = (np.fft.rfft(np.asarray(x[:n], float) - np.mean(x[:n])) for x in (i, e, d))
    dw = 2 * np.pi / (n * dt)
    kc = int(round(wc0 / dw))
    lead_ref = np.radians(lead0_deg)
    for _ in range(4):
        if kc - R < 1:
            kc = R + 1
        g, C, dof = _fit(I, E, D, kc, R, order, transient)
        m = _measures(g, kc, R, dw, ship, lead_ref)
        if m is None:
            return None
        r0 = m[0]
        if abs(r0) <= 0.5:
            break
        kc = int(round(m[1] / dw))
    base = np.array(m[1:])
    # delta method over the real and imaginary parts of g
    npar = g.size
    J = np.zeros((3, 2 * npar))
    for p in range(2 * npar):
        h = 1e-6 * max(1e-12, np.abs(g).max())
        gp = g.copy(); gp[p // 2] += h if p % 2 == 0 else 1j * h
        mp = _measures(gp, kc, R, dw, ship, np.radians(base[2]))
        if mp is None:
            return base, None, LAST_F
        J[:, p] = (np.array(mp[1:]) - base) / h
    S = np.zeros((2 * npar, 2 * npar))
    for a in range(npar):
        for b in range(npar):
            c = C[a, b]
            S[2*a, 2*b] = c.real / 2; S[2*a+1, 2*b+1] = c.real / 2
            S[2*a, 2*b+1] = -c.imag / 2; S[2*a+1, 2*b] = c.imag / 2
    sd = np.sqrt(np.maximum(np.diag(J @ S @ J.T), 0))
    q = t_dist.ppf(0.5 + conf / 2, 2 * dof)
    return base, np.stack([base - q * sd, base + q * sd], axis=1), LAST_F
