"""The dynamic-positioning kind: a person (or the automatic controller) holds a
thruster-driven vessel on station with a chosen allocator (Ioki & Kajiwara)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from shiphandling.shipdata.dp import load_dp_layout, load_vessel, load_weather
from shiphandling.sim.dp.allocation import AllocationError, check_allocator
from shiphandling.sim.dp.thrusters import LayoutError, ThrusterLayout
from shiphandling.sim.dp.vessel import Environment, VesselError, VesselParams
from shiphandling.sim.ship import ShipParamError
from shiphandling.sim.units import DEG
from shiphandling.specs.dp import DP_DEVICES, DPTrialSpec, allocator_for
from shiphandling.specs.operators import dp_operator_from_table

from ...checks import ProtocolError, boolean, number
from ..base import CheckedTrial, SpecContext, TrialKind, fmt_optional
from .replay import replay_dp, with_allocator
from .session import DPSession, dp_columns, dp_commander_for

__all__ = ["DPKind", "DP"]


@dataclass(frozen=True)
class DPResources:
    """What a DP trial's table names, loaded: vessel, thruster layout (its sector applied),
    weather, and the start offset and target poses (north m, east m, heading rad)."""

    vessel: VesselParams
    layout: ThrusterLayout
    weather: Environment
    start_offset: tuple[float, float, float]
    target: tuple[float, float, float]


def _pose(where: str, key: str, value) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise ProtocolError(f"{where}: {key} must be [north_m, east_m, heading_deg], "
                            f"got {value!r}")
    n, e, h = (number(where, key, v) for v in value)
    return (float(n), float(e), float(h) * DEG)


class DPKind(TrialKind):
    name = "dp"
    label = "DP"
    subject = "vessel"
    example_trial = {"name": "example", "allocator": "explicit", "weather": "moderate",
                     "duration_s": 30.0, "run_in_s": 5.0}
    spec_type = DPTrialSpec
    protocol_keys = frozenset({"vessel", "layout", "sector_deg", "allocator", "weather", "seed",
                               "duration_s", "run_in_s", "start_offset", "target", "device",
                               "feedback", "blind"})
    protocol_defaults = {"vessel": "DP60", "layout": "dp60", "allocator": "explicit",
                         "weather": "calm", "duration_s": 300.0, "run_in_s": 30.0,
                         "start_offset": [0.0, 0.0, 0.0], "target": [0.0, 0.0, 0.0],
                         "device": "keyboard", "feedback": False, "blind": True}
    devices = DP_DEVICES[:2]
    virtual_section = "virtual_dp"
    screen = "shiphandling.ui.screens.dp:DPScreen"
    score_columns = ("rms_position_m", "thrust_cost", "slew_limit_s", "azimuth_reversals")
    list_columns = ("allocator", "rms_position_m", "thrust_cost")
    replay_options = frozenset({"allocator", "sector"})
    score_name = "rms_position_m"
    monitor_channels = (("position offset (m)", ("position_offset_m",)),
                        ("heading offset (deg)", ("heading_offset_deg",)))
    monitor_score = ("rms position offset (m)", "position_offset_m")
    catalogue_columns = {"allocator": "TEXT"}
    monitor_summary = (("rms position", "rms_position_m", "m"),
                       ("thrust cost", "thrust_cost", ""),
                       ("slew-limited time", "slew_limit_s", "s"),
                       ("azimuth reversals", "azimuth_reversals", ""))

    # ------------------------------------------------------------- protocol
    def parse_virtual(self, table, where):
        try:
            return dp_operator_from_table({} if table is None else table, where)
        except ValueError as exc:
            raise ProtocolError(str(exc)) from None

    def check_trial(self, where: str, t: dict, base: Path) -> CheckedTrial:
        from ...checks import file_ref

        boolean(where, "feedback", t["feedback"])
        boolean(where, "blind", t["blind"])
        try:
            check_allocator(t["allocator"])
        except AllocationError as exc:
            raise ProtocolError(f"{where}: {exc}") from None
        if t["device"] not in self.devices:
            raise ProtocolError(f"{where}: device must be one of {list(self.devices)}, "
                                f"got {t['device']!r}")
        try:
            vessel = load_vessel(file_ref(t["vessel"], base))
            layout = load_dp_layout(file_ref(t["layout"], base))
            weather = load_weather(file_ref(t["weather"], base))
            if "sector_deg" in t:
                sector = number(where, "sector_deg", t["sector_deg"])
                try:
                    layout = layout.with_theta_max(sector * DEG)
                except LayoutError as exc:
                    raise ProtocolError(f"{where}: sector_deg: {exc}") from None
            vessel.check_layout(layout)
            allocator_for(t["allocator"], layout)
        except (VesselError, LayoutError, AllocationError, ShipParamError) as exc:
            raise ProtocolError(f"{where}: {exc}") from None
        return CheckedTrial(t, DPResources(vessel, layout, weather,
                                           _pose(where, "start_offset", t["start_offset"]),
                                           _pose(where, "target", t["target"])))

    def build_spec(self, ctx: SpecContext) -> DPTrialSpec:
        t, r = ctx.table, ctx.resolved
        return DPTrialSpec(**ctx.common(), vessel=r.vessel, layout=r.layout,
                           allocator=t["allocator"], weather=r.weather,
                           sector_deg=t.get("sector_deg"), target=r.target,
                           start_offset=r.start_offset, operator=ctx.virtual,
                           blind=t["blind"])

    # -------------------------------------------------------------- running
    def columns(self, spec) -> tuple[str, ...]:
        return dp_columns(spec.layout.n)

    def virtual_operator(self, spec):
        return dp_commander_for(spec)

    def session(self, spec, folder, helm, helm_info=None, extra_meta=None, inputs=None):
        gust, current = (None, None) if inputs is None else inputs
        return DPSession(spec, folder, helm, helm_info, extra_meta, gust=gust, current=current)

    def error_sample(self, obs) -> float:
        """Distance of midships from the target (m)."""
        return math.hypot(obs.offset[0], obs.offset[1])

    # ------------------------------------------------------ replay, analysis
    def replay(self, log, spec, out_dir=None, allocator=None, sector=None):
        """``allocator`` and ``sector`` (deg) re-allocate the recorded tau open loop."""
        new = with_allocator(spec, allocator, sector)
        folder = None
        if out_dir is not None:
            from shiphandling.specs.identity import trial_folder

            folder = trial_folder(out_dir, new)
        return replay_dp(log, spec, new, folder)

    def analyze(self, log, spec, key, options):
        from shiphandling.analysis.dp.trial import analyze_dp_trial

        return analyze_dp_trial(log.frame, spec, {**log.meta, "status": log.status}, key)

    def describe(self, d: dict) -> str:
        f = fmt_optional
        return (f"{d['key']}: DP {d['vessel']}, {d['allocator']}, weather {d['weather']} | "
                f"rms position {f(d['rms_position_m'], '.2f')} m, heading "
                f"{f(d['rms_heading_deg'], '.2f')} deg | J {f(d['thrust_cost'], '.1f')}, slew "
                f"limit {f(d['slew_limit_s'], '.1f')} s, {d['azimuth_reversals']} azimuth "
                f"reversals, rms force error {f(d['rms_force_error_N'], '.0f')} N")

    def study_summary(self, analyses) -> str:
        from shiphandling.analysis.dp.trial import allocator_table

        table = allocator_table(analyses)
        if table.empty:
            return ""
        cols = {"allocator": "allocator", "weather": "weather", "trials": "trials",
                "rms_position_m_mean": "pos m", "rms_heading_deg_mean": "hdg deg",
                "thrust_cost_mean": "J", "slew_limit_s_mean": "slew s",
                "azimuth_reversals_mean": "reversals", "rms_force_error_N_mean": "force err N"}
        shown = table[list(cols)].rename(columns=cols)
        shown["force err N"] = shown["force err N"].round(0)   # N: sub-newton is numerical noise
        return ("allocators compared (main trials, means):\n"
                + shown.to_string(index=False, float_format="%.3g"))

    def report_page(self, analysis, folder: Path) -> Path:
        from shiphandling.analysis.dp.report import write_dp_trial_report

        return write_dp_trial_report(analysis, folder)

    def report_section(self, analyses, pages, folder) -> str:
        from shiphandling.analysis.dp.report import dp_study_section

        return dp_study_section(analyses, pages, folder)

    def nmea_feed(self, spec, columns, settings):
        from ...nmea.feeds import DPFeed

        return DPFeed(columns, spec, settings)

    def catalogue_fields(self, spec: DPTrialSpec) -> dict:
        return {"ship": spec.vessel.name, "sea": spec.weather.name,
                "allocator": spec.allocator_label}


DP = DPKind()
