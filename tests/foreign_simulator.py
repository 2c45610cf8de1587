"""A small course-keeping simulator that shares no code with the project's (GUIDE,
"Testing as an adversary": a method tuned on its own simulator can share its blind
spots). It writes the CSV another lab would send (experiments/foreign.py's columns),
to be brought in with ``trials import`` and analysed like any log.

What differs from ``sim.core`` and ``synthetic_operators``:
- the loop is one linear continuous-time state-space model (ship (2.1) with alpha = 0,
  gear (2.2) without a rate limit, the helmsman's rational part), discretised *exactly*
  for a zero-order hold at a 0.01-s step (``scipy.signal.cont2discrete``, method
  ``zoh``) where the project integrates by Runge-Kutta at 0.05 s and the test helmsmen
  by Tustin's rule; the helmsman's delay is a buffer of that fine step;
- the disturbance is filtered white noise in the time domain, a resonant second-order
  band-pass plus a first-order low-pass (wind-like) part, where the project sums
  sinusoids of a sea spectrum; the remnant is white noise through a second-order
  low-pass (the test helmsmen's is first-order);
- every signal is sampled every fifth step (0.05 s) and written to six decimals.

The truth is the operator's analytic describing function with the ship model the
analysis uses (:func:`true_loop`, on its own fine grid and root finder)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.optimize import brentq
from scipy.signal import cont2discrete, tf2ss

FINE_DT = 0.01
SAMPLE_EVERY = 5
"""Samples written: every fifth fine step, 0.05 s."""


def _ss(num, den):
    A, B, C, D = tf2ss(num, den)
    return A, B[:, 0], C[0], float(D[0, 0])


def _discrete(num, den, dt):
    A, B, C, D = _ss(num, den)
    Ad, Bd, Cd, Dd, _ = cont2discrete((A, B[:, None], C[None], np.array([[D]])), dt, "zoh")
    return Ad, Bd[:, 0], Cd[0], float(Dd[0, 0])


def _filtered_noise(rng, n, dt, num, den, rms, n_runs):
    """``n_runs`` rows of white noise through num(s)/den(s) (ZOH-exact), scaled to ``rms``
    (rad or rad/s), with 600 s of the filter's run-in discarded."""
    Ad, Bd, Cd, Dd = _discrete(num, den, dt)
    warm = int(600 / dt)
    w = rng.standard_normal((n_runs, n + warm))
    x = np.zeros((n_runs, Ad.shape[0]))
    y = np.empty((n_runs, n + warm))
    for k in range(n + warm):
        y[:, k] = x @ Cd + Dd * w[:, k]
        x = x @ Ad.T + np.outer(w[:, k], Bd)
    y = y[:, warm:]
    return y * (rms / y.std(axis=1, keepdims=True))


def disturbance(rng, n, dt, n_runs, omega0=0.25, zeta=0.25, resonant_rms=0.0025,
                wind_omega=0.05, wind_rms=0.0015):
    """Yaw-rate disturbance i(t) (rad/s): a band-pass resonant at ``omega0`` (damping
    ``zeta``) plus a first-order low-pass at ``wind_omega``, each of the rms given."""
    res = _filtered_noise(rng, n, dt, [2 * zeta * omega0, 0.0],
                          [1.0, 2 * zeta * omega0, omega0 ** 2], resonant_rms, n_runs)
    wind = _filtered_noise(rng, n, dt, [1.0], [1 / wind_omega, 1.0], wind_rms, n_runs)
    return res + wind


def simulate(ship, helmsman_num, helmsman_den, tau_s, duration_s, seeds, remnant_deg=0.0,
             **disturbance_kw) -> list[pd.DataFrame]:
    """One foreign CSV frame per seed: the closed loop of helmsman
    num(s)/den(s) e^(-tau s) on heading error (course 0), the gear and the linear ship."""
    n = int(round(duration_s / FINE_DT))
    m = len(seeds)
    rng = np.random.default_rng([int(s) for s in seeds] + [4242])
    dist = disturbance(rng, n, FINE_DT, m, **disturbance_kw)
    remnant = (_filtered_noise(rng, n, FINE_DT, [1.0], [1 / 2.0 ** 2, 2 * 0.7 / 2.0, 1.0],
                               np.radians(remnant_deg), m) if remnant_deg else np.zeros((m, n)))
    # the plant: gear 1/(1 + TE s) then ship K (1 + T3 s) / (s (1 + T1 s)(1 + T2 s))
    plant_num = ship.K * np.array([ship.T3, 1.0])
    plant_den = np.polymul(np.polymul(np.polymul([ship.T1, 1.0], [ship.T2, 1.0]),
                                      [ship.TE_eff, 1.0]), [1.0, 0.0])
    Ag, Bg, Cg, _ = _discrete(plant_num, plant_den, FINE_DT)      # heading from delta*
    Agear, Bgear, Cgear, _ = _discrete([1.0], [ship.TE_eff, 1.0], FINE_DT)
    Ah, Bh, Ch, Dh = _discrete(helmsman_num, helmsman_den, FINE_DT)
    lag = int(round(tau_s / FINE_DT))
    xs, xg, xh = (np.zeros((m, A.shape[0])) for A in (Ag, Agear, Ah))
    psi_i = np.zeros(m)                      # the integral of i (exact for a held i)
    buf = np.zeros((max(lag, 1), m))
    k_out = np.arange(0, n, SAMPLE_EVERY)
    out = {c: np.empty((m, k_out.size)) for c in ("psi", "cmd", "rudder", "dist")}
    for k in range(n):
        psi = xs @ Cg + psi_i
        e = -psi
        if lag:
            u, buf[k % lag] = buf[k % lag].copy(), e
        else:
            u = e
        cmd = xh @ Ch + Dh * u + remnant[:, k]
        if k % SAMPLE_EVERY == 0:
            j = k // SAMPLE_EVERY
            out["psi"][:, j], out["cmd"][:, j] = psi, cmd
            out["rudder"][:, j], out["dist"][:, j] = xg @ Cgear, dist[:, k]
        xh = xh @ Ah.T + np.outer(u, Bh)
        xs = xs @ Ag.T + np.outer(cmd, Bg)
        xg = xg @ Agear.T + np.outer(cmd, Bgear)
        psi_i = psi_i + FINE_DT * dist[:, k]
    t = k_out * FINE_DT
    return [pd.DataFrame({"t_s": t, "heading_deg": np.degrees(out["psi"][i]),
                          "helm_cmd_deg": np.degrees(out["cmd"][i]),
                          "rudder_deg": np.degrees(out["rudder"][i]),
                          "disturbance_degps": np.degrees(out["dist"][i]),
                          "course_deg": 0.0}).round(6) for i in range(m)]


def helmsman_response(helmsman_num, helmsman_den, tau_s, omega) -> np.ndarray:
    """The simulated helmsman's describing function: its fine-step ZOH discretisation
    C (zI - A)^-1 B + D at z = exp(j omega FINE_DT), times the delay's buffer. (The ZOH
    holds the error over a step, half a step of delay: 0.04 deg at 0.14 rad/s, which
    the continuous num/den e^(-tau s) would leave in the estimator's error.)"""
    Ad, Bd, Cd, Dd = _discrete(helmsman_num, helmsman_den, FINE_DT)
    lag = int(round(tau_s / FINE_DT))
    z = np.exp(1j * np.atleast_1d(np.asarray(omega, float)) * FINE_DT)
    eye = np.eye(Ad.shape[0])
    H = np.array([Cd @ np.linalg.solve(zk * eye - Ad, Bd) + Dd for zk in z])
    return H * z ** -lag


def true_loop(ship, helmsman_num, helmsman_den, tau_s) -> tuple[float, float, float]:
    """(omega_c rad/s, phase margin deg, helmsman lead deg) of the simulated helmsman
    (:func:`helmsman_response`) with the ship and gear model the analysis uses: the
    highest crossing of |L| = 1 below 1 rad/s, by Brent's method."""
    def G(w):
        return helmsman_response(helmsman_num, helmsman_den, tau_s, w)[0]

    def L(w):
        s = 1j * w
        return G(w) * ship.K * (1 + ship.T3 * s) / (s * (1 + ship.T1 * s) * (1 + ship.T2 * s)
                                                    * (1 + ship.TE_eff * s))
    w = np.logspace(-2.5, 0, 4000)
    lm = np.log(np.abs([L(x) for x in w]))
    k = np.flatnonzero((lm[:-1] > 0) & (lm[1:] <= 0))[-1]
    wc = brentq(lambda x: np.log(np.abs(L(x))), w[k], w[k + 1], xtol=1e-12)
    margin = np.degrees(np.angle(-L(wc)))            # 180 deg + the phase of L
    return wc, margin, np.degrees(np.angle(G(wc)))

