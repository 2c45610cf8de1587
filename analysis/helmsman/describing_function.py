"""The helmsman's describing function G_H(j omega) from a closed-loop trial (ch. 2.3.2).

The helmsman is a linear part G_H plus a remnant n (Fig. 2.7): delta* = G_H e + n.
With the disturbance i(t) as the exogenous input and n uncorrelated with i (2.5),
(2.3)-(2.4) give

    G_H(j omega) = Phi_i,delta*(j omega) / Phi_i,e(j omega)                     (2.6)

(``e`` = ordered course - heading). Spectral method: Welch cross-spectra. Because
delta* - G_H e = n, the estimation error is G_hat - G = Phi_in_hat / Phi_ie, and
Phi_in_hat of uncorrelated signals averaged over n_d segments is a zero-mean circular
complex variable with E|Phi_in_hat|^2 = Phi_ii Phi_nn / n_d. Hence the error disc

    E|G_hat - G|^2 = Phi_nn / (n_d gamma_ie^2 Phi_ee),

with Phi_nn estimated from the residual delta* - G_hat e. A circular Gaussian
error lies inside radius r = sigma sqrt(-ln(1 - p)) with probability p; the band
drawn is that disc (gain and phase limits follow from it).

Multisine trials (Fourier-coefficient method): G_H = Delta*(omega_k) / E(omega_k) at
the excited lines of one or more whole periods; the remnant spectrum comes from the
non-excited lines, and the variance accounted for (VAF) is the share of delta*
power at the excited lines.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from shiphandling.sim.units import wrap_arg

from .cross_spectra import CrossSpectra, SpectralError, cross_spectra
from .resolution import FIRST_BIN, Resolution, choose_segment, segment_resolution

__all__ = ["DescribingFunction", "estimate_describing_function", "multisine_describing_function",
           "IdentificationError", "unwrap_from_low", "PRECISE_RELATIVE_RADIUS"]

PRECISE_RELATIVE_RADIUS = 1 - 10 ** (-1 / 20)
"""A bin is *resolved* when its confidence disc is at most this fraction of |G| (0.109):
its gain band then lies within +-1 dB and its phase band within +-6.3 deg."""


class IdentificationError(ValueError):
    """The describing function cannot be estimated from these signals (and why)."""


def unwrap_from_low(phase: np.ndarray) -> np.ndarray:
    """Unwrap a phase array (rad) so that its first value lies in (-pi, pi]."""
    p = np.unwrap(phase)
    return p - 2 * np.pi * np.round((p[0] - wrap_arg(p[0])) / (2 * np.pi))


@dataclass(frozen=True)
class DescribingFunction:
    """G_H estimate on ``omega`` (rad/s) with coherence, remnant and error radius.

    ``radius`` is the confidence-disc radius |G_hat - G| at probability ``confidence``.
    ``coherence`` is gamma^2 between i and delta*. ``remnant_share`` is the share of
    delta* power (in ``band``) not coherent with i. ``method`` is "welch",
    "multitaper" or "fourier" (multisine). ``resolution`` is the Welch segment used
    (None for the other methods); ``band`` starts no lower than the lowest frequency
    the estimate resolves.
    """

    omega: np.ndarray
    G: np.ndarray
    coherence: np.ndarray
    coherence_ie: np.ndarray
    radius: np.ndarray
    remnant_psd: np.ndarray
    remnant_share: float
    band: tuple[float, float]
    confidence: float
    method: str
    n_averages: float
    vaf: float | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)
    resolution: Resolution | None = None
    n_segments: int | None = None

    @property
    def resolved(self) -> np.ndarray:
        """Bins whose 95 % band lies within about +-1 dB (PRECISE_RELATIVE_RADIUS)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return self.radius / np.abs(self.G) <= PRECISE_RELATIVE_RADIUS

    @property
    def gain_db(self) -> np.ndarray:
        return 20 * np.log10(np.abs(self.G))

    @property
    def phase(self) -> np.ndarray:
        """Phase (rad), unwrapped from the lowest frequency."""
        return unwrap_from_low(np.angle(self.G))

    def gain_band_db(self) -> tuple[np.ndarray, np.ndarray]:
        a = np.abs(self.G)
        lo = np.where(self.radius < a, 20 * np.log10(np.maximum(a - self.radius, 1e-300)), -np.inf)
        return lo, 20 * np.log10(a + self.radius)

    def phase_band(self) -> np.ndarray:
        """Half-width (rad) of the phase band: asin(r / |G|), pi where r >= |G|."""
        ratio = self.radius / np.abs(self.G)
        return np.where(ratio < 1, np.arcsin(np.minimum(ratio, 1.0)), np.pi)

    def covers(self, G_true: np.ndarray) -> np.ndarray:
        """Whether each true value lies inside the confidence disc."""
        return np.abs(np.asarray(G_true) - self.G) <= self.radius

    def in_band(self) -> np.ndarray:
        return (self.omega >= self.band[0]) & (self.omega <= self.band[1])

    def coherence_mean(self) -> float:
        m = self.in_band()
        return float(np.mean(self.coherence[m])) if m.any() else float("nan")

    def to_dict(self) -> dict:
        """Per bin inside the band: omega (rad/s), gain_db, phase_deg, coherence,
        radius (of the confidence disc, in |G| units), gain_lo_db / gain_hi_db and
        phase_halfwidth_deg (the band), resolved; and the estimate's settings."""
        m = self.in_band()
        lo, hi = self.gain_band_db()
        res = self.resolution
        return {
            "method": self.method,
            "omega": self.omega[m].tolist(),
            "gain_db": self.gain_db[m].tolist(),
            "phase_deg": np.degrees(self.phase[m]).tolist(),
            "coherence": self.coherence[m].tolist(),
            "radius": self.radius[m].tolist(),
            "gain_lo_db": lo[m].tolist(),
            "gain_hi_db": hi[m].tolist(),
            "phase_halfwidth_deg": np.degrees(self.phase_band()[m]).tolist(),
            "resolved": self.resolved[m].tolist(),
            "confidence": self.confidence,
            "n_averages": self.n_averages,
            "n_segments": self.n_segments,
            "segment_s": res.segment_s if res else None,
            "segment_chosen_by": res.chosen_by if res else None,
            "lowest_resolvable_rad_s": res.lowest_rad_s if res else float(self.band[0]),
            "remnant_share": self.remnant_share,
            "vaf": self.vaf,
            "band_rad_s": list(self.band),
            "notes": list(self.notes),
        }


def error_radius(sigma2_1: np.ndarray, n_avg: float, confidence: float) -> np.ndarray:
    """Radius of the confidence disc of G_hat for ``n_avg`` averages.

    With the single-average error variance sigma2_1 = Phi_nn / (gamma_ie^2 Phi_ee)
    estimated from the same data, r^2 = F_{2, 2(n-1)}(p) sigma2_1 / (n - 1): the
    small-sample (F-distribution) form of Bendat & Piersol's frequency-response
    confidence region, which tends to the circular-Gaussian -ln(1-p) sigma2_1 / n.
    """
    from scipy.stats import f as f_dist

    n = max(float(n_avg), 1.0 + 1e-6)
    return np.sqrt(f_dist.ppf(confidence, 2, 2 * (n - 1)) * sigma2_1 / (n - 1))


def prewhitening_filter(i: np.ndarray, smooth_bins: int = 8, floor: float = 1e-3) -> np.ndarray:
    """Zero-phase gain 1/|I(omega)| (smoothed over +-smooth_bins lines, floored at
    ``floor`` of its peak) on the rfft grid of ``i``. Applied to i, e and delta* alike it
    leaves (2.6) unchanged but flattens the spectra, so that a narrow disturbance peak
    (a following sea's encounter-frequency fold) does not leak into its neighbours."""
    X = np.fft.rfft(np.asarray(i, float) - np.mean(i))
    k = np.ones(2 * smooth_bins + 1) / (2 * smooth_bins + 1)
    mag = np.sqrt(np.convolve(np.abs(X) ** 2, k, mode="same"))
    return 1.0 / np.maximum(mag, floor * mag.max())


def _filtered(x: np.ndarray, F: np.ndarray) -> np.ndarray:
    x = np.asarray(x, float)
    return np.fft.irfft(np.fft.rfft(x - x.mean()) * F, n=x.size)


def _check_signals(i, e, d):
    for name, x in (("disturbance i(t)", i), ("heading error e(t)", e), ("helm command", d)):
        x = np.asarray(x, float)
        if not np.all(np.isfinite(x)):
            raise IdentificationError(f"{name} has NaN samples; the describing function needs "
                                      "complete signals")
    if np.std(i) == 0:
        raise IdentificationError("the disturbance i(t) is zero (calm sea): (2.6) needs an "
                                  "exogenous input, so G_H cannot be identified")
    if np.std(d) == 0:
        raise IdentificationError("the helm command is constant: there is no helmsman "
                                  "response to identify")


def estimate_describing_function(
    i, e, d, dt: float, *, method: str = "welch", nperseg: int | None = None,
    window: str = "hann", overlap: float = 0.75, NW: float = 2.0,
    band: tuple[float, float] = (0.05, 1.0), confidence: float = 0.95, prewhiten: bool = False,
    segment_s: float | None = None, omega_ship: float | None = None,
) -> tuple[DescribingFunction, CrossSpectra]:
    """G_H by (2.6) from disturbance ``i``, error ``e`` and helm command ``d``.

    Returns the estimate and the cross-spectra it came from (for plots). The Welch
    segment is ``nperseg`` samples or ``segment_s`` seconds when given, otherwise
    chosen from the record and the ship's omega_theta_c ``omega_ship``
    (analysis.helmsman.resolution.choose_segment), with 75 % overlap (measured:
    halves the worst no-remnant gain error of 10-minute trials next to a narrow
    disturbance peak, 2.3 -> 1.1 dB, against 50 %); the first two bins above DC are
    not reported: the heading error's steep low-frequency spectrum leaks into them
    through the Hann main lobe (+-2 bins) and biases the ratio (measured: +0.9 to
    +1.5 dB at bin 2 on A10-10 in the heavy sea, whatever the trial length).
    ``method="multitaper"`` (NW tapers over the whole window) is the alternative
    for short records: finer resolution, fewer averages; its lowest
    (NW + 1) bins are not reported.
    """
    _check_signals(i, e, d)
    n = min(np.asarray(x).size for x in (i, e, d))
    resolution = None
    if method == "welch":
        try:
            resolution = (choose_segment(n, dt, omega_ship, segment_s) if nperseg is None
                          else segment_resolution(int(nperseg), dt, "explicit"))
        except ValueError as exc:
            raise IdentificationError(str(exc)) from None
        nperseg = resolution.nperseg
    if prewhiten:
        F = prewhitening_filter(i)
        i, e, d = (_filtered(x, F) for x in (i, e, d))
    try:
        cs = cross_spectra({"i": i, "e": e, "d": d}, dt, nperseg, window, overlap, method, NW)
    except SpectralError as exc:
        raise IdentificationError(f"cannot estimate spectra: {exc}") from None
    w = cs.omega
    with np.errstate(divide="ignore", invalid="ignore"):
        G = cs("i", "d") / cs("i", "e")
        S_nn = (cs("d", "d") - 2 * np.real(G * cs("d", "e")) + np.abs(G) ** 2 * cs("e", "e"))
        S_nn = np.maximum(S_nn.real, 0.0)
        g_ie = cs.coherence("i", "e")
        sigma2_1 = S_nn / (g_ie * cs("e", "e"))
    radius = error_radius(np.nan_to_num(sigma2_1, nan=np.inf, posinf=np.inf), cs.dof, confidence)
    coh = cs.coherence("i", "d")
    first = FIRST_BIN if method == "welch" else int(NW) + 1
    keep = np.arange(w.size) >= first
    band = (max(float(band[0]), float(w[first]) if first < w.size else np.inf), float(band[1]))
    m = keep & (w >= band[0]) & (w <= band[1])
    notes = []
    if cs.n_segments < 4:
        what = "tapers" if method == "multitaper" else "segments"
        notes.append(f"only {cs.n_segments} {what} averaged: wide confidence band")
    if not m.any():
        raise IdentificationError(f"no estimate frequencies inside the band {band} rad/s "
                                  f"(resolution {w[1]:.4f} rad/s)")
    Sdd = cs("d", "d")
    share = float(np.sum((1 - coh[m]) * Sdd[m]) / np.sum(Sdd[m])) if np.sum(Sdd[m]) > 0 else float("nan")
    df = DescribingFunction(w[keep], G[keep], coh[keep], g_ie[keep], radius[keep],
                            S_nn[keep], share, band, confidence, method, cs.dof,
                            notes=tuple(notes), resolution=resolution,
                            n_segments=cs.n_segments)
    return df, cs


def multisine_describing_function(i, e, d, dt: float, lines, period_s: float, *,
                                  band: tuple[float, float] = (0.0, np.inf),
                                  confidence: float = 0.95) -> DescribingFunction:
    """Fourier-coefficient estimate at the excited ``lines`` (multiples of 1/period_s).

    The signals must cover whole periods (the analysed window after the run-in). The
    remnant spectrum at each excited line is the mean power of delta* - G e over the
    nearest non-excited lines; the error radius follows from it as for the spectral
    estimate with one average per period.
    """
    _check_signals(i, e, d)
    N = int(round(period_s / dt))
    n_per = len(np.asarray(d)) // N
    if n_per < 1:
        raise IdentificationError(f"the analysed window is shorter than one multisine period "
                                  f"({period_s:g} s)")
    cut = n_per * N
    E = np.fft.rfft(np.asarray(e, float)[:cut] - np.mean(e[:cut]))
    D = np.fft.rfft(np.asarray(d, float)[:cut] - np.mean(d[:cut]))
    I = np.fft.rfft(np.asarray(i, float)[:cut] - np.mean(i[:cut]))
    k = np.asarray(lines, int) * n_per
    G = D[k] / E[k]
    excited = np.zeros(D.size, bool)
    excited[k] = True
    free = np.flatnonzero(~excited)
    free = free[(free > 0)]
    # remnant power per line near each excited line (4 nearest non-excited lines each side)
    nearest = np.array([free[np.argsort(np.abs(free - kk))[:8]] for kk in k])
    remnant_lines = np.mean(np.abs(D[nearest]) ** 2, axis=1)
    err_lines = np.mean(np.abs(E[nearest]) ** 2, axis=1)
    omega = 2 * np.pi * k / (cut * dt)
    # Var(G_hat) ~ P_nn / |E_k|^2, with the remnant seen at nearby lines
    with np.errstate(divide="ignore", invalid="ignore"):
        # one complex average per period; the remnant level comes from 8 nearby lines
        radius = np.sqrt(-np.log(1 - confidence) * remnant_lines / (n_per * np.abs(E[k]) ** 2))
        coh = np.abs(D[k]) ** 2 / (np.abs(D[k]) ** 2 + remnant_lines)
        coh_ie = np.abs(E[k]) ** 2 / (np.abs(E[k]) ** 2 + err_lines)
    total = np.sum(np.abs(D[1:]) ** 2)
    vaf = float(np.sum(np.abs(D[k]) ** 2) / total) if total > 0 else float("nan")
    scale = 2 * dt / (cut * 2 * np.pi)        # periodogram -> one-sided density in omega
    band = (max(band[0], float(omega.min())), min(band[1], float(omega.max())))
    notes = ()
    if np.max(np.abs(I[~excited][1:])) > 1e-6 * np.max(np.abs(I[k])):
        notes = ("the disturbance has power off the excited lines (not a pure multisine over "
                 "the window)",)
    return DescribingFunction(omega, G, coh, coh_ie, radius, remnant_lines * scale,
                              1.0 - vaf, band, confidence, "fourier", float(n_per), vaf=vaf,
                              notes=notes)
