"""Typed parameters of the virtual helmsmen, validated once, each able to build its
controller for a ship (sim.controllers).

SI with the unit in the name (``TD_s``, ``remnant_rms_rad``, ``remnant_omega_radps``);
the gain ``Kp`` is rad/rad. A gain left None is tuned by
:func:`sim.controllers.tune_lead` so the loop crosses over where the ship needs the
least lead (ch. 2.3.2), with ``margin_deg`` of phase margin. The protocol's
``[virtual]`` table (degrees at the edge) is turned into these by specs.operators.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from .controllers import ControllerError, McRuerHelmsman, PDAutopilot, PDHelmsman, tune_lead
from .core import DEFAULT_DT
from .human_operators import HumanTraits
from .ship import ShipParams
from .units import DEG

__all__ = ["AutopilotParams", "PDParams", "McRuerParams", "ExternalParams", "OperatorParams",
           "OPERATOR_PARAMS", "make_operator"]


def _check(owner: str, name: str, value, minimum: float = 0.0, strict: bool = False,
           optional: bool = False) -> None:
    if value is None and optional:
        return
    ok = (not isinstance(value, bool) and isinstance(value, (int, float))
          and math.isfinite(value) and (value > minimum if strict else value >= minimum))
    if not ok:
        rule = f"{'>' if strict else '>='} {minimum:g}"
        raise ControllerError(f"{owner} helmsman: {name} must be a finite number {rule}, "
                              f"got {value!r}")


class _Params:
    kind = ""
    _positive: tuple[str, ...] = ()     # > 0 (None allowed for tuned gains)
    _nonneg: tuple[str, ...] = ()       # >= 0

    def __post_init__(self):
        for name in self._positive:
            _check(self.kind, name, getattr(self, name), strict=True,
                   optional=name in ("Kp", "TD_s", "TL_s"))
        for name in self._nonneg:
            _check(self.kind, name, getattr(self, name),
                   optional=name in ("Kp", "TD_s", "TL_s"))

    def to_dict(self) -> dict:
        return {"kind": self.kind, **asdict(self)}


@dataclass(frozen=True)
class AutopilotParams(_Params):
    """PD autopilot Kp (e - TD r) of Appendix IV, optionally with a weather-adjust
    block (sim.weather_adjust: deadband | backlash | dualgain of width ``wa_width_rad``
    and inner gain ``wa_low_gain``)."""

    Kp: float | None = None
    TD_s: float | None = None
    margin_deg: float = 30.0
    weather_adjust: str | None = None
    wa_width_rad: float = 1.0 * DEG
    wa_low_gain: float = 0.1
    kind = "autopilot"
    _positive = ("Kp",)
    _nonneg = ("TD_s", "margin_deg", "wa_width_rad", "wa_low_gain")

    def __post_init__(self):
        super().__post_init__()
        if self.weather_adjust not in (None, "deadband", "backlash", "dualgain"):
            raise ControllerError(f"autopilot: weather_adjust must be deadband, backlash or "
                                  f"dualgain, got {self.weather_adjust!r}")

    def build(self, ship: ShipParams, dt: float = DEFAULT_DT) -> PDAutopilot:
        Kp, TD = self.Kp, self.TD_s
        if Kp is None or TD is None:
            Kp_t, TD_t, _ = tune_lead(ship, self.margin_deg)
            Kp, TD = (Kp_t if Kp is None else Kp), (TD_t if TD is None else TD)
        wa = None
        if self.weather_adjust:
            from .weather_adjust import make_weather_adjust

            try:
                wa = make_weather_adjust(self.weather_adjust, self.wa_width_rad, self.wa_low_gain)
            except ValueError as exc:
                raise ControllerError(str(exc)) from None
        return PDAutopilot(Kp, TD, dt=dt, weather_adjust=wa)


@dataclass(frozen=True)
class PDParams(_Params):
    """PD helmsman: the autopilot law after a reaction delay ``tau_s``, plus a remnant."""

    Kp: float | None = None
    TD_s: float | None = None
    tau_s: float = 0.3
    remnant_rms_rad: float = 0.0
    remnant_omega_radps: float = 2.0
    margin_deg: float = 30.0
    kind = "pd"
    _positive = ("Kp", "remnant_omega_radps")
    _nonneg = ("TD_s", "tau_s", "remnant_rms_rad", "margin_deg")

    def build(self, ship: ShipParams, dt: float = DEFAULT_DT) -> PDHelmsman:
        Kp, TD = self.Kp, self.TD_s
        if Kp is None or TD is None:
            Kp_t, TD_t, _ = tune_lead(ship, self.margin_deg, lambda w: w * self.tau_s)
            Kp, TD = (Kp_t if Kp is None else Kp), (TD_t if TD is None else TD)
        return PDHelmsman(Kp, TD, dt=dt, tau=self.tau_s, remnant_rms=self.remnant_rms_rad,
                          remnant_omega=self.remnant_omega_radps)


@dataclass(frozen=True)
class McRuerParams(_Params):
    """McRuer operator Kp (1 + TL s)/(1 + TI s) e^(-tau s)/(1 + TN s) + remnant."""

    Kp: float | None = None
    TL_s: float | None = None
    TI_s: float = 1.0
    tau_s: float = 0.3
    TN_s: float = 0.2
    remnant_rms_rad: float = 0.0
    remnant_omega_radps: float = 2.0
    margin_deg: float = 30.0
    kind = "mcruer"
    _positive = ("Kp", "TI_s", "TN_s", "remnant_omega_radps")
    _nonneg = ("TL_s", "tau_s", "remnant_rms_rad", "margin_deg")

    def build(self, ship: ShipParams, dt: float = DEFAULT_DT) -> McRuerHelmsman:
        Kp, TL = self.Kp, self.TL_s
        if Kp is None or TL is None:
            TI, TN, tau = self.TI_s, self.TN_s, self.tau_s
            lag = lambda w: w * tau + math.atan(w * TI) + math.atan(w * TN)  # noqa: E731
            Kp_pd, TD, w = tune_lead(ship, self.margin_deg, lag)
            gain_lag = math.hypot(1, w * TI) * math.hypot(1, w * TN)
            Kp = Kp_pd * gain_lag if Kp is None else Kp
            TL = TD if TL is None else TL
        return McRuerHelmsman(Kp, TL, TI=self.TI_s, tau=self.tau_s, TN=self.TN_s, dt=dt,
                              remnant_rms=self.remnant_rms_rad,
                              remnant_omega=self.remnant_omega_radps)


@dataclass(frozen=True)
class ExternalParams(_Params):
    """A helmsman who steered outside this simulator: a person at another lab's station,
    or another simulator's virtual operator (``source`` says which, free text). Logs
    that name it are read, listed, analysed, exported and replayed against their
    recorded helm like any other (experiments.foreign imports them); nothing can
    simulate it, so a protocol that asks for it is refused when its trials would run."""

    source: str = ""
    kind = "external"

    def __post_init__(self):
        if not isinstance(self.source, str):
            raise ControllerError(f"external helmsman: source must be text, got {self.source!r}")

    def build(self, ship: ShipParams, dt: float = DEFAULT_DT):
        raise ControllerError("a helmsman of kind 'external' steered outside this simulator "
                              f"({self.source or 'no source given'}): its logs can be "
                              "analysed and replayed, but no trial can be run with it")


OperatorParams = AutopilotParams | PDParams | McRuerParams | HumanTraits | ExternalParams
OPERATOR_PARAMS = {c.kind: c for c in (PDParams, McRuerParams, AutopilotParams, HumanTraits,
                                       ExternalParams)}
"""The parameter type of each virtual-helmsman kind."""


def make_operator(params: OperatorParams, ship: ShipParams, dt: float = DEFAULT_DT):
    """The controller of ``params`` for ``ship`` at time step ``dt`` (s)."""
    return params.build(ship, dt)
