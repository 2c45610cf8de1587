"""Ship and steering-gear parameters (Hasegawa 1982, ch. 2.2 and Appendix II).

The ship is Nomoto's nonlinear second-order response model (AII.1)::

    T1 T2 r'' + (T1 + T2) r' + r + alpha r^3 = K delta + K T3 delta'

and the steering gear is the rate-limited first-order lag (AII.2)::

    TE delta' + delta = delta*,   |delta'| <= delta_dot_max,  |delta| <= delta_max

Sign convention (owned by this module): heading psi and yaw rate r are positive
clockwise (to starboard); rudder delta is positive so that a course-stable ship
(K > 0) turns to starboard. A course-unstable ship has K < 0 and T1 < 0.

Units inside are SI and radians: K in 1/s, time constants in s, alpha in s^2
(multiplying r^3 with r in rad/s), angles in rad, rates in rad/s.

Nondimensional indices are made dimensional with L/V (seed README)::

    K = K' (V/L),   T = T' (L/V),   alpha = alpha'_deg (180/pi)^2 (L/V)^2

where alpha'_deg is the nondimensional alpha' in deg^-2 as printed in Tables 2.3
and 4.1 (the nondimensional rate r' = r L/V measured in degrees).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, fields, replace

from .units import DEG

__all__ = [
    "ShipParamError",
    "ShipParams",
    "with_recorded_speeds",
    "DEG",
    "alpha_from_loop_width",
    "loop_width",
]

class ShipParamError(ValueError):
    """A ship or steering-gear parameter is missing, non-finite or out of range."""


@dataclass(frozen=True)
class ShipParams:
    """Validated, immutable parameters of ship + steering gear (AII.1), (AII.2).

    Parameters
    ----------
    name : str
        Preset or user name.
    K : float
        Rudder gain (1/s). Negative for a course-unstable ship.
    T1, T2, T3 : float
        Nomoto time constants (s). T1 < 0 for a course-unstable ship; T2 > 0.
    alpha : float
        Cubic yaw-rate coefficient of (AII.1) (s^2, r in rad/s).
    TE : float
        Steering-gear time constant with one pump unit running (s), >= 0.
    rate_max : float
        Rudder rate limit with one pump unit (rad/s), > 0.
    rudder_max : float
        Rudder angle limit (rad), default 35 deg.
    L : float
        Ship length (m).
    V : float
        Ship speed (m/s). ``L / V`` is the ship's one L/V: the one its nondimensional
        indices were made dimensional with, and the one its maneuvers (track lengths in
        ship lengths) and the IMO criteria use.
    pumps : int
        Number of running pump units, 1 or 2. Two halve TE and double the rate
        limit (ch. 2.5, D5-5').
    note : str
        Free text: provenance of the values (which were inferred).
    wind_f_deg : tuple of (gamma_T rad, f deg)
        The hull's equivalent-rudder coefficients f(gamma_A) of Table 4.2 (4.13) by
        true wind direction, resolved when the ship is loaded; empty when the seed
        tabulates none (sim.sea_spectra's stand-in applies).
    V_disturbance : float or None
        The speed (m/s) the disturbance models use (apparent wind (4.11), encounter
        frequency (4.8)) when the source gives one that differs from ``V``: the E- and
        D-series' speeds of Table 4.2, which the seed used "for the ships' response to
        waves" while the indices were made dimensional with the L/V of the name (below
        Table 4.2). None: ``V``.
    """

    name: str
    K: float
    T1: float
    T2: float
    T3: float
    alpha: float
    TE: float
    rate_max: float
    L: float
    V: float
    rudder_max: float = 35.0 * DEG
    pumps: int = 1
    note: str = ""
    wind_f_deg: tuple[tuple[float, float], ...] = ()
    V_disturbance: float | None = None

    def __post_init__(self) -> None:
        numeric = [f.name for f in fields(self)
                   if f.name not in ("name", "note", "pumps", "wind_f_deg")
                   and not (f.name == "V_disturbance" and self.V_disturbance is None)]
        for field_name in numeric:
            value = getattr(self, field_name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise ShipParamError(
                    f"ship {self.name!r}: field {field_name!r} must be a number, got {value!r}"
                )
            if not math.isfinite(value):
                raise ShipParamError(
                    f"ship {self.name!r}: field {field_name!r} must be finite, got {value!r}"
                )
        _require(self, "T2", self.T2 > 0, "must be > 0 s")
        _require(self, "T3", self.T3 >= 0, "must be >= 0 s")
        _require(self, "K", self.K != 0, "must be non-zero (1/s)")
        _require(self, "T1", self.T1 != 0, "must be non-zero (s)")
        _require(self, "TE", self.TE >= 0, "must be >= 0 s")
        _require(self, "rate_max", self.rate_max > 0, "must be > 0 rad/s")
        _require(
            self, "rudder_max", 0 < self.rudder_max <= math.pi / 2, "must be in (0, 90] deg"
        )
        _require(self, "L", self.L > 0, "must be > 0 m")
        _require(self, "V", self.V > 0, "must be > 0 m/s")
        if self.V_disturbance is not None:
            _require(self, "V_disturbance", self.V_disturbance > 0, "must be > 0 m/s")
        if self.pumps not in (1, 2) or isinstance(self.pumps, bool):
            raise ShipParamError(
                f"ship {self.name!r}: field 'pumps' must be 1 or 2, got {self.pumps!r}"
            )

    # ------------------------------------------------------------------ derived
    @property
    def course_unstable(self) -> bool:
        """True where the linear ship is course-unstable (pole 1/|T1| in the RHP)."""
        return self.T1 < 0

    @property
    def TE_eff(self) -> float:
        """Steering-gear time constant with the running pumps (s): TE / pumps."""
        return self.TE / self.pumps

    @property
    def rate_max_eff(self) -> float:
        """Rudder rate limit with the running pumps (rad/s): rate_max * pumps."""
        return self.rate_max * self.pumps

    @property
    def L_over_V(self) -> float:
        """Length-to-speed ratio of the ship's own L and V (s): the one L/V of its
        dynamics, maneuvers and criteria."""
        return self.L / self.V

    @property
    def disturbance_speed(self) -> float:
        """The speed the disturbance models use (m/s): ``V_disturbance`` or ``V``."""
        return self.V if self.V_disturbance is None else self.V_disturbance

    def wind_f_deg_at(self, gamma_T: float) -> float | None:
        """Table 4.2's f(gamma_A) (deg) of this hull at true wind direction gamma_T (rad),
        or None where the seed tabulates none."""
        for g, f in self.wind_f_deg:
            if abs(g - gamma_T) < 1e-6:
                return f
        return None

    def with_pumps(self, pumps: int) -> "ShipParams":
        """The same ship with ``pumps`` pump units running (ch. 2.5)."""
        return replace(self, pumps=pumps)

    def to_dict(self) -> dict:
        """Plain dict of the fields (SI, radians), for JSON sidecars (no wind_f_deg
        key when the hull has none, as in sidecars written before it existed)."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        if self.wind_f_deg:
            d["wind_f_deg"] = [list(p) for p in self.wind_f_deg]
        else:
            del d["wind_f_deg"]
        if self.V_disturbance is None:       # as in sidecars written before it existed
            del d["V_disturbance"]
        return d

    @classmethod
    def from_dict(cls, data: dict) -> "ShipParams":
        """Inverse of :meth:`to_dict`; unknown or missing keys raise ShipParamError."""
        names = {f.name for f in fields(cls)}
        unknown = set(data) - names
        if unknown:
            raise ShipParamError(f"unknown ship field(s): {sorted(unknown)}")
        required = {"name", "K", "T1", "T2", "T3", "alpha", "TE", "rate_max", "L", "V"}
        missing = required - set(data)
        if missing:
            raise ShipParamError(
                f"ship {data.get('name', '?')!r}: missing field(s) {sorted(missing)}"
            )
        data = dict(data)
        data["wind_f_deg"] = tuple((float(g), float(f)) for g, f in data.get("wind_f_deg", ()))
        return cls(**data)

    @classmethod
    def from_nondimensional(
        cls,
        name: str,
        *,
        K_nd: float,
        T1_nd: float,
        T2_nd: float,
        T3_nd: float,
        alpha_nd_deg: float,
        L_over_V: float,
        TE: float,
        rate_max: float,
        L: float | None = None,
        V: float | None = None,
        rudder_max: float = 35.0 * DEG,
        pumps: int = 1,
        note: str = "",
        wind_f_deg: tuple[tuple[float, float], ...] = (),
        V_disturbance: float | None = None,
    ) -> "ShipParams":
        """Build from nondimensional indices K', T1', T2', T3', alpha' (deg^-2).

        ``L_over_V`` (s) makes them dimensional: K = K' V/L, T = T' L/V,
        alpha = alpha'_deg (180/pi)^2 (L/V)^2, and it is the ship's one L/V: ``L``
        and ``V`` default to L = 100 m and V = L / L_over_V, and giving both with
        another ratio is refused (ShipParamError). A source speed that differs (the E
        series' V of Table 4.2, 7.03 m/s for E50 where L / (L/V) = 6 m/s) is
        ``V_disturbance``: the disturbance models use it, nothing else does.
        """
        if not (isinstance(L_over_V, numbers.Real) and math.isfinite(L_over_V) and L_over_V > 0):
            raise ShipParamError(f"ship {name!r}: field 'L_over_V' must be > 0 s, got {L_over_V!r}")
        if L is not None and V is not None and abs(L / V / L_over_V - 1.0) > ONE_L_OVER_V_TOL:
            raise ShipParamError(
                f"ship {name!r}: L = {L:g} m and V = {V:g} m/s give L/V = {L / V:.4g} s, not "
                f"the L_over_V = {L_over_V:g} s that makes its indices dimensional; a ship "
                f"has one L/V. Leave V out (V = L / L_over_V = {L / L_over_V:.4g} m/s) and "
                f"give V_disturbance = {V:g} if the disturbance models should use that speed")
        if L is None:
            L = 100.0 if V is None else V * L_over_V
        if V is None:
            V = L / L_over_V
        return cls(
            name=name,
            K=K_nd / L_over_V,
            T1=T1_nd * L_over_V,
            T2=T2_nd * L_over_V,
            T3=T3_nd * L_over_V,
            alpha=alpha_nd_deg / DEG**2 * L_over_V**2,
            TE=TE,
            rate_max=rate_max,
            L=L,
            V=V,
            rudder_max=rudder_max,
            pumps=pumps,
            note=note,
            wind_f_deg=wind_f_deg,
            V_disturbance=V_disturbance,
        )


def with_recorded_speeds(recorded: ShipParams, current: ShipParams) -> ShipParams:
    """``recorded`` (a ship read from a sidecar) as it would be written now, when it
    predates ``V_disturbance``: a D- or E-series ship then kept the disturbance's speed
    in ``V``; now ``V`` is ``L / (L/V)`` of the name and that speed is
    ``V_disturbance``. The physics (the indices and the disturbance's speed) is the
    same, so a complete trial recorded before the change still counts as done."""
    if (recorded.V_disturbance is None and current.V_disturbance is not None
            and recorded.V == current.V_disturbance and recorded.L == current.L):
        return replace(recorded, V=current.V, V_disturbance=current.V_disturbance)
    return recorded


ONE_L_OVER_V_TOL = 1e-6
"""Relative difference between L / V and L_over_V taken as one L/V (rounding in a file)."""


def _require(ship: ShipParams, field_name: str, ok: bool, rule: str) -> None:
    if not ok:
        raise ShipParamError(
            f"ship {ship.name!r}: field {field_name!r} {rule}, got {getattr(ship, field_name)!r}"
        )


def loop_width(K: float, alpha: float) -> float:
    """Full width 2*delta_c (rad) of the spiral-test hysteresis loop of (AII.1).

    In a steady turn r' = r'' = delta' = 0, so r + alpha r^3 = K delta. For an
    unstable ship (K < 0, alpha < 0) d(delta)/dr vanishes at r_c^2 = -1/(3 alpha),
    where delta_c = (2/3) r_c / K. Returns 0 for a ship without a loop
    (alpha >= 0: a single-valued spiral curve).
    """
    if alpha >= 0:
        return 0.0
    r_c = math.sqrt(-1.0 / (3.0 * alpha))
    return 2.0 * abs(2.0 / 3.0 * r_c / K)


def alpha_from_loop_width(K: float, width: float) -> float:
    """Inverse of :func:`loop_width`: alpha (s^2) giving loop width ``width`` (rad).

    From delta_c = (2/3) r_c / |K| and r_c^2 = -1/(3 alpha):
    alpha = -4 / (27 K^2 delta_c^2). Width 0 gives alpha = 0 (no loop).
    """
    if not (math.isfinite(width) and width >= 0):
        raise ShipParamError(f"loop width must be a finite angle >= 0 rad, got {width!r}")
    if width == 0:
        return 0.0
    delta_c = width / 2.0
    return -4.0 / (27.0 * K**2 * delta_c**2)
