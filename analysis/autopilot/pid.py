"""The Bech PID autopilot with filter (ch. 4.6.2, (4.20)-(4.25), Table 4.3).

G_PID(s) = K_R (1 + s tau_PH)/(s tau_PH) * (1 + s K_CR tau_CR)/(1 + s tau_CR) * 1/(1 + s tau_D)   (4.20)

The derivative part (1 + s K_CR tau_CR)/(1 + s tau_CR) leads by at most
phi_max = 90 - 2 atan(sqrt(1/K_CR)) deg at omega = 1/(sqrt(K_CR) tau_CR) (4.23) -
the seed's (4.22) gives the arithmetic mean of the corner frequencies, which is not
where the maximum lies; the geometric mean is (computed here, see the test) - and by at
least phi_min = 45 - atan(1/K_CR) deg at the corners 1/(K_CR tau_CR) and 1/tau_CR (4.24).
It corresponds to the PD law with Kp = K_R, TD = K_CR tau_CR (4.25).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["bech_pid", "PhaseLead", "phase_lead", "derivative_phase"]


def bech_pid(s, K_R: float, tau_PH: float, K_CR: float, tau_CR: float, tau_D: float):
    """G_PID(s) of (4.20) at complex ``s``."""
    s = np.asarray(s, complex)
    return (K_R * (1 + s * tau_PH) / (s * tau_PH) * (1 + s * K_CR * tau_CR) / (1 + s * tau_CR)
            / (1 + s * tau_D))


def derivative_phase(omega, K_CR: float, tau_CR: float) -> np.ndarray:
    """Phase (deg) of the derivative part (1 + j w K_CR tau_CR)/(1 + j w tau_CR)."""
    w = np.asarray(omega, float)
    return np.degrees(np.arctan(w * K_CR * tau_CR) - np.arctan(w * tau_CR))


@dataclass(frozen=True)
class PhaseLead:
    K_CR: float
    phi_max_deg: float
    phi_min_deg: float
    omega_max_tau: float      # omega * tau_CR where the lead is largest
    TD_over_tau_CR: float     # TD = K_CR tau_CR (4.25)

    def to_dict(self) -> dict:
        return asdict(self)


def phase_lead(K_CR: float) -> PhaseLead:
    """Maximum and minimum lead (deg) of the derivative part over 1/(K_CR tau_CR) <= omega
    <= 1/tau_CR, by (4.23) and (4.24)."""
    if not (isinstance(K_CR, (int, float)) and math.isfinite(K_CR) and K_CR >= 1):
        raise ValueError(f"K_CR must be a number >= 1, got {K_CR!r}")
    phi_max = 90.0 - 2 * math.degrees(math.atan(math.sqrt(1.0 / K_CR)))
    phi_min = 45.0 - math.degrees(math.atan(1.0 / K_CR))
    return PhaseLead(float(K_CR), phi_max, phi_min, 1.0 / math.sqrt(K_CR), float(K_CR))
