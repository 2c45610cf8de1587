"""Azimuth-thruster layouts and the allocation geometry of Ioki & Kajiwara, (1)-(10), (26)-(28).

Body axes: x forward, y to starboard, N positive clockwise seen from above. Thruster i
at (x_i, y_i) has the centre direction delta_i0 of its sector and the sector half-width
theta_i,max (0..90 deg). Its force is split into T_i,x along the centre direction and
T_i,y across it (theta_i = delta_i - delta_i0, (1)); the angle delta_i is the force
direction in body axes (0 = +x force, i.e. jet astern). Then (2), (26)-(28):

    A_ex T_ex = tau = (X, Y, N),
    a_ex,i = [[cos d0, -sin d0], [sin d0, cos d0], [-y cos d0 + x sin d0, y sin d0 + x cos d0]]

A_ex = U [Sigma_1 0] [V1 V2]^T (3); every solution is T_ex = A+ tau + V2 c (4) with
||T_ex||^2 = ||A+ tau||^2 + ||c||^2 (5). The sector conditions (6) are homogeneous in
T_ex, G T_ex <= 0, and become B c <= D tau with B = G V2, D = -G A+ ((7)-(10)).

Rows of G per thruster (redundant rows left out, so that no region is duplicated):
theta = 90 deg: -T_x <= 0 only ((8), (9) vanish); 0 < theta < 90: the two side rows
+-T_y - tan(theta) T_x <= 0 (they imply T_x >= 0); theta = 0: T_x >= 0 and T_y = 0 (two
opposite rows; only the online QP handles this case).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from ..units import DEG, wrapped_deg

__all__ = ["Thruster", "ThrusterLayout", "LayoutError", "check_sector"]


class LayoutError(ValueError):
    """A thruster layout is unusable (too few thrusters, rank-deficient, bad angle)."""


def check_sector(theta_max: float) -> float:
    """A sector half-width (rad) in [0, 90] deg, or LayoutError saying so (the one
    place the rule lives)."""
    if not (isinstance(theta_max, (int, float)) and math.isfinite(theta_max)
            and 0 <= theta_max <= math.pi / 2 + 1e-12):
        shown = theta_max / DEG if isinstance(theta_max, (int, float)) else theta_max
        raise LayoutError(f"sector half-width must be in [0, 90] deg, got {shown!r} deg")
    return float(theta_max)


@dataclass(frozen=True)
class Thruster:
    """One azimuth thruster; lengths in m (or any unit, consistently), angles in rad."""

    name: str
    x: float
    y: float
    center: float
    theta_max: float = math.pi / 2
    thrust_max: float = math.inf
    slew_rate_max: float = math.inf     # rad/s (DP station)
    thrust_rate_max: float = math.inf   # per s (DP station)


@dataclass(frozen=True)
class ThrusterLayout:
    """Thrusters of one vessel and the allocation matrices derived from them."""

    thrusters: tuple[Thruster, ...]
    name: str = "layout"

    def __post_init__(self):
        if len(self.thrusters) < 2:
            raise LayoutError(f"layout {self.name!r}: needs at least 2 thrusters, "
                              f"got {len(self.thrusters)}")
        for t in self.thrusters:
            for k in ("x", "y", "center", "theta_max"):
                if not math.isfinite(getattr(t, k)):
                    raise LayoutError(f"thruster {t.name!r}: {k} must be finite")
            try:
                check_sector(t.theta_max)
            except LayoutError as exc:
                raise LayoutError(f"thruster {t.name!r}: {exc}") from None
        s = np.linalg.svd(self.A, compute_uv=False)
        if s[-1] <= 1e-9 * s[0]:
            raise LayoutError(f"layout {self.name!r}: A_ex is rank-deficient (singular values "
                              f"{np.round(s, 6).tolist()}): the thrusters cannot produce every "
                              "X, Y, N (e.g. all at one point)")

    @property
    def n(self) -> int:
        return len(self.thrusters)

    def with_theta_max(self, theta_max: float) -> "ThrusterLayout":
        """Every thruster with the same sector half-width (rad, checked by
        :func:`check_sector`)."""
        check_sector(theta_max)
        return ThrusterLayout(tuple(replace(t, theta_max=theta_max) for t in self.thrusters),
                              self.name)

    @cached_property
    def A(self) -> np.ndarray:
        """A_ex (3 x 2n) of (2)."""
        cols = []
        for t in self.thrusters:
            c, s = math.cos(t.center), math.sin(t.center)
            cols.append([c, s, -t.y * c + t.x * s])
            cols.append([-s, c, t.y * s + t.x * c])
        return np.array(cols).T

    @cached_property
    def svd(self):
        """U, Sigma_1, V1, V2 of (3)."""
        U, S, Vt = np.linalg.svd(self.A)
        V = Vt.T
        return U, S, V[:, :3], V[:, 3:]

    @cached_property
    def A_pinv(self) -> np.ndarray:
        U, S, V1, _ = self.svd
        return V1 @ np.diag(1 / S) @ U.T

    @cached_property
    def G(self) -> np.ndarray:
        """Sector rows G T_ex <= 0 (see the module docstring)."""
        rows = []
        for i, t in enumerate(self.thrusters):
            ix, iy = 2 * i, 2 * i + 1
            if t.theta_max >= math.pi / 2 - 1e-12 or t.theta_max <= 1e-12:
                r = np.zeros(2 * self.n)
                r[ix] = -1.0
                rows.append(r)
            if t.theta_max < math.pi / 2 - 1e-12:
                tan = math.tan(t.theta_max)
                for sign in (1.0, -1.0):
                    r = np.zeros(2 * self.n)
                    r[iy], r[ix] = sign, -tan
                    rows.append(r)
        return np.array(rows)

    @cached_property
    def B(self) -> np.ndarray:
        """B of (10): sector rows in null-space coordinates c."""
        return self.G @ self.svd[3]

    @cached_property
    def D(self) -> np.ndarray:
        """D of (10): d(tau) = D tau."""
        return -self.G @ self.A_pinv

    def forces(self, T_ex: np.ndarray) -> np.ndarray:
        """tau = A_ex T_ex (any leading batch axes)."""
        return np.asarray(T_ex) @ self.A.T

    def thrust_and_angle(self, T_ex: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Thrusts |T_i| and force directions delta_i (deg, -180..180]) of T_ex (..., 2n)."""
        T = np.asarray(T_ex, float)
        tx, ty = T[..., 0::2], T[..., 1::2]
        thrust = np.hypot(tx, ty)
        centers = np.array([t.center for t in self.thrusters])
        theta = np.where(thrust > 1e-12, np.arctan2(ty, tx), 0.0)   # idle: the centre direction
        ang = wrapped_deg(centers + theta)
        return thrust, ang

    def sector_violation(self, T_ex: np.ndarray) -> np.ndarray:
        """Largest G T_ex (<= 0 inside every sector), per row of a batch."""
        return np.max(np.asarray(T_ex) @ self.G.T, axis=-1)

    def to_dict(self) -> dict:
        """The layout in the TOML schema of shipdata.dp (None for no limit)."""
        def finite(v, scale=1.0):
            return v / scale if math.isfinite(v) else None
        return {"name": self.name, "thrusters": [
            {"name": t.name, "x": t.x, "y": t.y, "center_deg": t.center / DEG,
             "theta_max_deg": t.theta_max / DEG, "thrust_max": finite(t.thrust_max),
             "slew_rate_max_degps": finite(t.slew_rate_max, DEG),
             "thrust_rate_max": finite(t.thrust_rate_max),
             # the exact radians, so that a sidecar rebuilds the layout bit for bit
             "exact_rad": [t.center, t.theta_max, t.slew_rate_max]} for t in self.thrusters]}
