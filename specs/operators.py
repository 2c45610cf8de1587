"""Virtual helmsmen and the automatic DP controller: from a protocol table (degrees
at the edge) or a sidecar to sim's typed parameters, once, and back.

Protocol ``[virtual]`` keys: ``kind = pd | mcruer | autopilot | human``; gains ``Kp``
(rad/rad), time constants ``TD``, ``TL``, ``TI``, ``tau``, ``TN`` (s), the remnant
``remnant_rms_deg`` (deg) and ``remnant_omega`` (rad/s), ``margin_deg`` (phase margin
the tuned gains aim at), and for the autopilot ``weather_adjust = deadband | backlash |
dualgain``, ``wa_width_deg``, ``wa_low_gain``. Each kind accepts only its own keys.
``[virtual_dp]``: ``omega_n`` (rad/s), ``zeta``, ``wind_feedforward``,
``wind_filter_s`` (s).
``kind = human`` (sim.human_operators, human limits): ``style = linear | bangbang |
bangbang_deadzone``, ``lead_max_deg``, ``margin_deg``, ``tau``, ``TN``,
``crossover_scale``, ``remnant_rms_deg``, ``remnant_omega``, ``extra_rudder_deg``,
``deadzone_deg``, ``hysteresis_deg``; what is not given is the population median
(sim.population). With ``population_seed`` (an integer), what is not given is drawn for
each participant by their number from that population instead (sim.population.
HumanPopulation; the sidecar records the drawn traits and ``drawn_as``).
``kind = external`` (sim.operator_params.ExternalParams): a helmsman who steered outside
this simulator, ``source`` (text) saying who or what; for imported logs
(experiments.foreign), never simulated.

A sidecar stores the typed fields (SI, exact); sidecars written before that stored
the protocol table, which is read the same way as a protocol.
"""

from __future__ import annotations

from dataclasses import fields

from shiphandling.sim.controllers import ControllerError
from shiphandling.sim.dp.controller import DPControllerParams
from shiphandling.sim.operator_params import OPERATOR_PARAMS, OperatorParams
from shiphandling.sim.units import DEG

__all__ = ["operator_from_table", "operator_from_dict", "dp_operator_from_table",
           "OperatorError", "OPERATOR_KINDS", "SIMULATED_KINDS", "VIRTUAL_KEYS",
           "VIRTUAL_DP_KEYS"]

OPERATOR_KINDS = tuple(OPERATOR_PARAMS)
SIMULATED_KINDS = tuple(k for k in OPERATOR_KINDS if k != "external")
"""The kinds a trial can be run with (``external`` only describes imported logs)."""

# protocol key -> (typed field, factor to SI) per kind
_COMMON = {"Kp": ("Kp", 1.0), "margin_deg": ("margin_deg", 1.0)}
_REMNANT = {"tau": ("tau_s", 1.0), "remnant_rms_deg": ("remnant_rms_rad", DEG),
            "remnant_omega": ("remnant_omega_radps", 1.0)}
_TABLE_KEYS = {
    "pd": {**_COMMON, "TD": ("TD_s", 1.0), **_REMNANT},
    "mcruer": {**_COMMON, "TL": ("TL_s", 1.0), "TI": ("TI_s", 1.0), "TN": ("TN_s", 1.0),
               **_REMNANT},
    "human": {"style": ("style", None), "lead_max_deg": ("lead_max_rad", DEG),
              "margin_deg": ("margin_rad", DEG), "tau": ("tau_s", 1.0), "TN": ("TN_s", 1.0),
              "crossover_scale": ("crossover_scale", 1.0),
              "remnant_rms_deg": ("remnant_rms_rad", DEG),
              "remnant_omega": ("remnant_omega_radps", 1.0),
              "extra_rudder_deg": ("extra_rudder_rad", DEG), "deadzone_deg": ("deadzone_rad", DEG),
              "hysteresis_deg": ("hysteresis_rad", DEG)},
    "autopilot": {**_COMMON, "TD": ("TD_s", 1.0), "weather_adjust": ("weather_adjust", None),
                  "wa_width_deg": ("wa_width_rad", DEG), "wa_low_gain": ("wa_low_gain", 1.0)},
    "external": {"source": ("source", None)},
}
VIRTUAL_KEYS = {"kind", "population_seed"} | {k for keys in _TABLE_KEYS.values() for k in keys}
VIRTUAL_DP_KEYS = {f.name for f in fields(DPControllerParams)}


class OperatorError(ValueError):
    """A virtual helmsman or DP controller table is invalid (the message names the key)."""


def operator_from_table(table: dict, where: str = "[virtual]") -> OperatorParams:
    """Typed helmsman parameters from a protocol ``[virtual]`` table."""
    if not isinstance(table, dict):
        raise OperatorError(f"{where}: must be a table, got {table!r}")
    kind = table.get("kind", "mcruer")
    if kind not in _TABLE_KEYS:
        raise OperatorError(f"{where}: kind must be one of {list(OPERATOR_KINDS)}, got {kind!r}")
    known = _TABLE_KEYS[kind]
    if kind == "human" and "population_seed" in table:
        return _population(table, where)
    unknown = sorted(set(table) - set(known) - {"kind"})
    if unknown:
        raise OperatorError(f"{where}: unknown key(s) {unknown} for a {kind!r} helmsman; "
                            f"known: {sorted(known)}")
    values = {}
    for key, value in table.items():
        if key == "kind":
            continue
        name, factor = known[key]
        if factor is not None:
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise OperatorError(f"{where}: {key} must be a number, got {value!r}")
            value = value * factor if factor != 1.0 else float(value)
        values[name] = value
    try:
        return OPERATOR_PARAMS[kind](**values)
    except ControllerError as exc:
        raise OperatorError(f"{where}: {exc}") from None


def _population(table: dict, where: str):
    """``[virtual] kind = "human"`` with ``population_seed``: the explicit keys checked
    as a human helmsman's, then kept as the overrides of every participant's draw."""
    from shiphandling.sim.population import HumanPopulation

    seed = table["population_seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise OperatorError(f"{where}: population_seed must be a whole number >= 0, "
                            f"got {seed!r}")
    rest = {k: v for k, v in table.items() if k != "population_seed"}
    given = operator_from_table(rest, where)
    names = {_TABLE_KEYS["human"][k][0] for k in rest if k != "kind"}
    overrides = tuple((n, getattr(given, n)) for n in sorted(names) if n != "style")
    return HumanPopulation(seed, given.style, overrides)


def operator_from_dict(d: dict) -> OperatorParams:
    """Typed helmsman parameters from a sidecar's ``operator`` (typed fields, or the
    protocol table of older sidecars)."""
    kind = d.get("kind", "mcruer")
    cls = OPERATOR_PARAMS.get(kind)
    rest = {k: v for k, v in d.items() if k != "kind"}
    if cls is not None and set(rest) <= {f.name for f in fields(cls)}:
        try:
            return cls(**rest)
        except ControllerError as exc:
            raise OperatorError(f"sidecar operator: {exc}") from None
    return operator_from_table(d, "sidecar operator")


def dp_operator_from_table(table: dict, where: str = "[virtual_dp]") -> DPControllerParams:
    """Typed automatic-DP settings from a ``[virtual_dp]`` table or a sidecar."""
    if not isinstance(table, dict):
        raise OperatorError(f"{where}: must be a table, got {table!r}")
    rest = {k: v for k, v in table.items() if k != "kind"}
    unknown = sorted(set(rest) - VIRTUAL_DP_KEYS)
    if unknown:
        raise OperatorError(f"{where}: unknown key(s) {unknown}; known: {sorted(VIRTUAL_DP_KEYS)}")
    try:
        return DPControllerParams(**rest)
    except ValueError as exc:
        raise OperatorError(f"{where}: {exc}") from None
