"""The course-keeping kind: a helmsman keeps an unstable ship on course in wind and
waves (Hasegawa ch. 2); protocol keys, spec, session, replay, analysis and report."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from shiphandling.analysis.report.rounding import interval_text
from shiphandling.shipdata.seas import load_sea
from shiphandling.shipdata.ships import legacy_wind_f_deg, load_ship
from shiphandling.sim.sea_spectra import SpectrumError
from shiphandling.sim.sea import SeaState
from shiphandling.sim.ship import ShipParamError, ShipParams
from shiphandling.sim.units import DEG
from shiphandling.specs.course import DEVICES, DISTURBANCE_KINDS, INSTRUMENTS, TrialSpec
from shiphandling.specs.operators import operator_from_table

from ...checks import ProtocolError, boolean, file_ref, number
from ..base import CheckedTrial, SpecContext, TrialKind, fmt_optional
from .replay import replay_course
from .session import COLUMNS, CourseSession

__all__ = ["CourseKind", "HELMSMAN_SEED_TAG", "helmsman_rng"]



@dataclass(frozen=True)
class CourseResources:
    """What a course-keeping trial's table names, loaded: its ship and its sea."""

    ship: ShipParams
    sea: SeaState


HELMSMAN_SEED_TAG = 0x48454C4D
"""Third word of a virtual helmsman's seed, after the trial seed and participant number."""


def helmsman_rng(spec: TrialSpec) -> np.random.Generator:
    """The virtual helmsman's generator of a trial: ``default_rng([seed, participant
    number, HELMSMAN_SEED_TAG])`` (its remnant)."""
    from shiphandling.specs.identity import participant_number

    return np.random.default_rng([spec.seed, participant_number(spec.participant),
                                  HELMSMAN_SEED_TAG])


class CourseKind(TrialKind):
    name = "course"
    label = "course-keeping"
    example_trial = {"name": "example", "ship": "A10-10", "sea": "heavy", "duration_s": 120.0,
                     "run_in_s": 10.0}
    spec_type = TrialSpec
    protocol_keys = frozenset({"ship", "sea", "disturbance", "seed", "multisine_band",
                               "multisine_lines", "duration_s", "run_in_s", "course_deg",
                               "rot_indicator", "device", "feedback", "instruments"})
    protocol_defaults = {"sea": "calm", "disturbance": "random", "multisine_band": [0.01, 1.0],
                         "multisine_lines": "prime", "duration_s": 300.0, "run_in_s": 30.0,
                         "course_deg": 0.0, "rot_indicator": True, "device": "keyboard",
                         "feedback": False, "instruments": list(INSTRUMENTS)}
    devices = DEVICES[:3]
    virtual_section = "virtual"
    screen = "shiphandling.ui.screens.course:CourseKeepingScreen"
    score_columns = ("rms_heading_deg", "rms_rudder_deg", "theta_c_deg", "crossover_rad_s",
                     "phase_margin_deg", "helmsman_lead_deg", "coherence_mean")
    list_columns = ("rms_heading_deg",)
    replay_options = frozenset({"ship"})
    score_name = "rms_heading_deg"
    monitor_channels = (("heading error (deg)", ("heading_error_deg",)),
                        ("helm delta* and rudder delta (deg)", ("helm_cmd_deg", "rudder_deg")))
    monitor_score = ("rms heading error (deg)", "heading_error_deg")
    monitor_summary = (("rms heading error", "rms_heading_deg", "deg"),
                       ("rms rudder", "rms_rudder_deg", "deg"),
                       ("crossover", "crossover_rad_s", "rad/s"),
                       ("phase margin", "phase_margin_deg", "deg"),
                       ("helmsman lead", "helmsman_lead_deg", "deg"),
                       ("coherence", "coherence_mean", ""),
                       ("theta_c", "theta_c_deg", "deg"))

    # ------------------------------------------------------------- protocol
    def parse_virtual(self, table, where):
        try:
            return operator_from_table({"kind": "mcruer"} if table is None else table, where)
        except ValueError as exc:
            raise ProtocolError(str(exc)) from None

    def check_trial(self, where: str, t: dict, base: Path) -> CheckedTrial:
        if "ship" not in t:
            raise ProtocolError(f"{where}: missing key 'ship'")
        for key in ("rot_indicator", "feedback"):
            boolean(where, key, t[key])
        inst = t["instruments"]
        if not isinstance(inst, list) or not set(inst) <= set(INSTRUMENTS) or \
                len(set(inst)) != len(inst):
            raise ProtocolError(f"{where}: instruments must be a list of distinct names from "
                                f"{list(INSTRUMENTS)}, got {inst!r}")
        for key, allowed in (("disturbance", DISTURBANCE_KINDS), ("device", self.devices),
                             ("multisine_lines", ("prime", "all"))):
            if t[key] not in allowed:
                raise ProtocolError(f"{where}: {key} must be one of {list(allowed)}, "
                                    f"got {t[key]!r}")
        band = t["multisine_band"]
        if (not isinstance(band, list) or len(band) != 2
                or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                           and math.isfinite(v) for v in band)
                or not 0 < band[0] < band[1] <= 100.0):
            raise ProtocolError(f"{where}: multisine_band must be [lo, hi] rad/s with "
                                f"0 < lo < hi <= 100, got {band!r}")
        course = t["course_deg"]
        if isinstance(course, list):
            if not course or not all(isinstance(p, list) and len(p) == 2 for p in course):
                raise ProtocolError(f"{where}: course_deg schedule must be [[t_s, deg], ...]")
            times = [number(where, "course_deg time", p[0], minimum=0) for p in course]
            for p in course:
                number(where, "course_deg", p[1], minimum=-360, maximum=360)
            if times[0] != 0 or times != sorted(times):
                raise ProtocolError(f"{where}: course_deg schedule must start at t = 0 and "
                                    "increase")
        else:
            number(where, "course_deg", course, minimum=-360, maximum=360)
        try:
            return CheckedTrial(t, CourseResources(load_ship(file_ref(t["ship"], base)),
                                                   load_sea(file_ref(t["sea"], base))))
        except (ShipParamError, SpectrumError) as exc:
            raise ProtocolError(f"{where}: {exc}") from None

    def build_spec(self, ctx: SpecContext) -> TrialSpec:
        t = ctx.table
        course = t["course_deg"]
        schedule = (((0.0, float(course) * DEG),) if not isinstance(course, list)
                    else tuple((float(a), float(b) * DEG) for a, b in course))
        return TrialSpec(
            **ctx.common(), ship=ctx.resolved.ship, sea=ctx.resolved.sea,
            disturbance=t["disturbance"],
            multisine_band=tuple(float(v) for v in t["multisine_band"]),
            multisine_lines=t["multisine_lines"], course_schedule=schedule,
            rot_indicator=bool(t["rot_indicator"]), operator=_for_participant(ctx),
            instruments=tuple(t["instruments"]))

    def spec_from_dict(self, d: dict, format_version: int) -> TrialSpec:
        if format_version < 2 and isinstance(d.get("ship"), dict) \
                and "wind_f_deg" not in d["ship"]:
            # format 1 applied Table 4.2 by the ship's name; keep reading it so
            d = dict(d, ship=dict(d["ship"], wind_f_deg=legacy_wind_f_deg(d["ship"]["name"])))
        return TrialSpec.from_dict(d)

    def with_operator(self, spec: TrialSpec, table: dict) -> TrialSpec:
        from dataclasses import replace

        return replace(spec, operator=self.parse_virtual(table, "--operator"))

    # -------------------------------------------------------------- running
    def columns(self, spec) -> tuple[str, ...]:
        return COLUMNS

    def virtual_operator(self, spec: TrialSpec):
        op = spec.operator.build(spec.ship, spec.dt)
        op.reset(helmsman_rng(spec))
        return op

    def session(self, spec, folder, helm, helm_info=None, extra_meta=None, inputs=None):
        return CourseSession(spec, folder, helm, helm_info, extra_meta, disturbance=inputs)

    def batch_key(self, spec):
        from .batch_run import batch_key

        return batch_key(spec)

    def run_together(self, sessions):
        from ...trial_log import float_strings
        from .batch_run import log_columns, run_histories

        # the sessions' controllers (built and tuned when the trials were opened) give
        # the batched helm its coefficients; it draws from fresh generators of the seeds
        h = run_histories([s.spec for s in sessions], [s.disturbance for s in sessions],
                          [s.helm for s in sessions], [helmsman_rng(s.spec) for s in sessions])
        t = float_strings(h.t)                      # the same times in every trial's log
        return [log_columns(h, j, getattr(s.helm, "raw", float("nan")), t)
                for j, s in enumerate(sessions)]

    def score_together(self, specs, tolerance_deg):
        from shiphandling.specs.course import trial_disturbance

        from .batch_run import run_scores

        return run_scores(specs, [trial_disturbance(s)[0] for s in specs],
                          [helmsman_rng(s) for s in specs], tolerance_deg)

    def error_sample(self, obs) -> float:
        """Heading error (deg)."""
        return obs.error / DEG

    # ------------------------------------------------------ replay, analysis
    def replay(self, log, spec, out_dir=None, ship=None):
        folder = None
        if out_dir is not None:
            from shiphandling.specs.identity import trial_folder

            folder = trial_folder(out_dir, spec.with_ship(ship) if ship else spec)
        return replay_course(log, spec, folder, ship=ship)

    def analyze(self, log, spec, key, options):
        from shiphandling.analysis.helmsman.trial import analyze_trial

        return analyze_trial(log.frame, spec, {**log.meta, "status": log.status}, key, options)

    def describe(self, d: dict) -> str:
        f = fmt_optional

        def measure(name, ci_name, fmt):
            """The value rounded to its interval (analysis.report.rounding), as the trial
            page and the study page print it; ``fmt`` without one."""
            v, interval = d.get(name), d.get(ci_name)
            if v is None or not interval or not math.isfinite(v):
                return f(v, fmt)
            return interval_text(v, *interval)

        flags = f" | flags: {', '.join(d['flags'])}" if d.get("flags") else ""
        if d.get("scores", {}).get("lost_control"):
            flags = (f" | control lost by {d['scores']['time_to_loss_s']:.0f} s after the "
                     "run-in" + flags)
        if d.get("withheld"):
            flags = f" | loop withheld: {d['withheld']['crossover_rad_s']}" + flags
        return (f"{d['key']}: {d['ship']} theta_c {f(d['theta_c_deg'], '.1f')} deg | "
                f"crossover {measure('crossover_rad_s', 'crossover_ci_rad_s', '.3f')} rad/s, "
                f"phase margin {measure('phase_margin_deg', 'phase_margin_ci_deg', '.1f')} deg, helmsman lead "
                f"{measure('helmsman_lead_deg', 'helmsman_lead_ci_deg', '.1f')} deg | "
                f"rms heading error {f(d['rms_heading_deg'], '.2f')} deg, rudder "
                f"{f(d['rms_rudder_deg'], '.2f')} deg | coherence {f(d['coherence_mean'], '.2f')}"
                f"{flags}")

    def study_summary(self, analyses) -> str:
        from shiphandling.analysis.helmsman.study_summary import ship_summary_text

        return ship_summary_text(analyses)

    def report_page(self, analysis, folder: Path) -> Path:
        from shiphandling.analysis.helmsman.report import write_trial_report

        return write_trial_report(analysis, folder)

    def report_section(self, analyses, pages, folder) -> str:
        from shiphandling.analysis.helmsman.report import course_study_section

        return course_study_section(analyses, pages, folder)

    def nmea_feed(self, spec, columns, settings):
        from ...nmea.feeds import CourseFeed

        return CourseFeed(columns, spec, settings)

    def catalogue_fields(self, spec: TrialSpec) -> dict:
        return {"ship": spec.ship.name, "sea": spec.sea.name}


COURSE = CourseKind()


def _for_participant(ctx):
    """The spec's helmsman: a population's (sim.population.HumanPopulation) is the
    participant's own draw, numbered by their id (P007 -> 7; an id without digits by its
    CRC32)."""
    from shiphandling.specs.identity import participant_number

    operator = ctx.virtual
    if not hasattr(operator, "for_participant"):
        return operator
    return operator.for_participant(max(1, participant_number(ctx.participant)))
