"""A sea state: wind and waves of one condition (ch. 4.5.1, Appendix III), in radians.

The shipped states and the loader that resolves a name or a TOML path are in
shipdata.seas; degrees live only in the files.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from .sea_spectra import SpectrumError
from .units import DEG

__all__ = ["SeaState", "SeaStateError"]


class SeaStateError(SpectrumError):
    """A sea state is unknown, incomplete or out of range."""


@dataclass(frozen=True)
class SeaState:
    """Wind and waves of one condition. Angles in rad, speeds in m/s.

    Parameters
    ----------
    name : str
    wind_mps : float
        Mean true wind speed U_T at 10 m (m/s), >= 0.
    gamma_T : float
        True wind direction relative to the bow (rad); 0 = head wind (4.11).
    wave_height_m : float
        Significant wave height H_1/3 (m), >= 0.
    wave_period_s : float
        Mean wave period T_v (s), > 0 (ignored when the height is 0).
    chi : float
        Encounter angle with the waves (rad); 0 = following sea (4.9).
    drag : float
        Surface drag coefficient k of (AIII.3), default 0.003 over water.
    f_deg : float or None
        Equivalent-rudder coefficient f(gamma_A) (deg) to use for every ship;
        None = the ship's Table 4.2 value (ShipParams.wind_f_deg) where tabulated,
        else the stand-in of sim.sea_spectra.
    C_psi : float
        Gain of the stand-in wave yaw RAO (sim.sea_spectra.default_yaw_rao).
    rao_file : str
        Where a tabulated RAO came from (a CSV path, for the record).
    description : str
    rao : tuple of two tuples, or None
        The tabulated yaw RAO (omega rad/s, psi per zeta rad/m) read from
        ``rao_file`` when the sea state was loaded; None = the stand-in RAO.
    """

    name: str
    wind_mps: float
    gamma_T: float
    wave_height_m: float
    wave_period_s: float
    chi: float
    drag: float = 0.003
    f_deg: float | None = None
    C_psi: float = 0.3
    rao_file: str = ""
    description: str = ""
    rao: tuple[tuple[float, ...], tuple[float, ...]] | None = None

    def __post_init__(self):
        def bad(field, rule):
            raise SeaStateError(
                f"sea state {self.name!r}: {field} {rule}, got {getattr(self, field)!r}")

        for f in ("wind_mps", "gamma_T", "wave_height_m", "wave_period_s", "chi", "drag", "C_psi"):
            v = getattr(self, f)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                bad(f, "must be a finite number")
        if self.wind_mps < 0:
            bad("wind_mps", "must be >= 0 m/s")
        if self.wave_height_m < 0:
            bad("wave_height_m", "must be >= 0 m")
        if self.wave_period_s <= 0:
            bad("wave_period_s", "must be > 0 s")
        if self.drag <= 0:
            bad("drag", "must be > 0")
        if self.C_psi < 0:
            bad("C_psi", "must be >= 0")
        if self.f_deg is not None and not math.isfinite(self.f_deg):
            bad("f_deg", "must be finite")

    @property
    def calm(self) -> bool:
        """No wind and no waves."""
        return self.wind_mps == 0 and self.wave_height_m == 0

    def to_dict(self) -> dict:
        """Fields in the file's units (deg), for reports."""
        d = self.fields_dict()
        d["gamma_T_deg"] = d.pop("gamma_T") / DEG
        d["encounter_deg"] = d.pop("chi") / DEG
        return d

    def fields_dict(self) -> dict:
        """The fields as they are (radians), for sidecars: ``SeaState(**d)`` rebuilds it
        (``rao`` only when tabulated, as in sidecars written before it existed)."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        if d["rao"] is None:
            del d["rao"]
        else:
            d["rao"] = [list(d["rao"][0]), list(d["rao"][1])]
        return d

    @classmethod
    def from_fields(cls, d: dict) -> "SeaState":
        """Inverse of :meth:`fields_dict`."""
        d = dict(d)
        if d.get("rao") is not None:
            d["rao"] = (tuple(map(float, d["rao"][0])), tuple(map(float, d["rao"][1])))
        return cls(**d)
