"""Study protocols (TOML): blocks of trials, ordered per participant, reproducibly.

Schema (see ``experiments/data/default_protocol.toml`` for a commented example)::

    [study]      name, description, instructions, dt (s), order_seed
    [defaults]   any trial key, applied to every trial unless the trial sets it
    [virtual]    the virtual helmsman for headless runs: kind = pd | mcruer |
                 autopilot, and its parameters in SI (Kp, TD, TL, TI, tau, TN,
                 remnant_rms_deg, remnant_omega); an autopilot may add
                 weather_adjust = deadband | backlash | dualgain, wa_width_deg, wa_low_gain
    [[block]]    name, practice (bool), order = fixed | random | latin, rest_s
    [virtual_dp] the automatic DP controller for headless DP trials: omega_n
                 (rad/s), zeta, wind_feedforward, wind_filter_s (sim.dp.DPController)
    [[block.trial]]  a course-keeping trial (kind = "course", the default): name,
                 ship, sea, disturbance = random | multisine | none, seed,
                 multisine_band = [lo, hi] (rad/s), multisine_lines = prime | all,
                 duration_s, run_in_s, course_deg (a number, or [[t_s, deg], ...]),
                 rot_indicator, device = keyboard | joystick | mouse, feedback
    [[block.trial]]  a DP trial (kind = "dp"): name, vessel, layout, sector_deg
                 (0..90, every thruster; default: the layout's own), allocator =
                 conventional | qp | explicit, weather, seed (wind gust),
                 duration_s, run_in_s, start_offset = [north_m, east_m, heading_deg]
                 from the target, target = [north_m, east_m, heading_deg],
                 device = keyboard | joystick, feedback

Keys of ``[defaults]`` apply to the trials of the kind they belong to (shared ones,
such as duration_s, to both). Vessels, layouts and weather are names from
sim.dp_catalog or TOML paths (relative to the protocol file).

Ordering per participant (seeded, reproducible): ``random`` shuffles a block with
``numpy.random.default_rng([order_seed, participant_number, block_index])``;
``latin`` uses row (participant_number mod n) of a Williams-balanced Latin square
(each trial precedes every other equally often for even n). The participant number
is the integer in the participant id (``P007`` -> 7), or a CRC32 of the id.

A trial without a ``seed`` gets one from a CRC32 of study and trial name, so every
participant meets the same disturbance in the same trial.
"""

from __future__ import annotations

import math
import re
import zlib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from sim.allocation import ALLOCATORS, AllocationError
from sim.catalog_files import read_toml
from sim.controllers import OPERATOR_KINDS
from sim.dp_catalog import load_dp_layout, load_vessel, load_weather
from sim.presets import load_ship
from sim.sea import load_sea
from sim.ship import DEG, ShipParamError
from sim.spectra import SpectrumError
from sim.thrusters import LayoutError
from sim.vessel import VesselError

from .dp_spec import DP_DEVICES, DPTrialSpec, allocator_for
from .trial_spec import DEVICES, DISTURBANCE_KINDS, TrialSpec

__all__ = ["ProtocolError", "Study", "load_protocol", "DEFAULT_PROTOCOL", "participant_number",
           "williams_row"]


class ProtocolError(ValueError):
    """A protocol file is malformed; the message names the file and the key."""


def DEFAULT_PROTOCOL() -> Path:  # noqa: N802 - a path, resolved lazily
    """The shipped default protocol (what ``make run`` uses)."""
    return Path(str(resources.files("experiments") / "data" / "default_protocol.toml"))


STUDY_KEYS = {"name", "description", "instructions", "dt", "order_seed"}
BLOCK_KEYS = {"name", "practice", "order", "rest_s", "trial"}
TRIAL_KEYS = {"name", "kind", "ship", "sea", "disturbance", "seed", "multisine_band",
              "multisine_lines", "duration_s", "run_in_s", "course_deg", "rot_indicator", "device",
              "feedback"}
DP_TRIAL_KEYS = {"name", "kind", "vessel", "layout", "sector_deg", "allocator", "weather", "seed",
                 "duration_s", "run_in_s", "start_offset", "target", "device", "feedback"}
VIRTUAL_DP_KEYS = {"omega_n", "zeta", "wind_feedforward", "wind_filter_s"}
TRIAL_KINDS = ("course", "dp")
VIRTUAL_KEYS = {"kind", "Kp", "TD", "TL", "TI", "tau", "TN", "remnant_rms_deg", "remnant_omega",
                "margin_deg", "weather_adjust", "wa_width_deg", "wa_low_gain"}
TRIAL_DEFAULTS = {"sea": "calm", "disturbance": "random", "multisine_band": [0.01, 1.0],
                  "multisine_lines": "prime", "duration_s": 300.0, "run_in_s": 30.0,
                  "course_deg": 0.0, "rot_indicator": True, "device": "keyboard",
                  "feedback": False}
DP_TRIAL_DEFAULTS = {"vessel": "DP60", "layout": "dp60", "allocator": "explicit",
                     "weather": "calm", "duration_s": 300.0, "run_in_s": 30.0,
                     "start_offset": [0.0, 0.0, 0.0], "target": [0.0, 0.0, 0.0],
                     "device": "keyboard", "feedback": False}


def participant_number(participant: str) -> int:
    """Integer in the id (P007 -> 7), or CRC32 of the id when it has no digits."""
    digits = re.findall(r"\d+", participant)
    return int(digits[-1]) if digits else zlib.crc32(participant.encode())


def williams_row(n: int, row: int) -> list[int]:
    """Row ``row`` of a Williams Latin square of order n: 0, 1, n-1, 2, n-2, ... shifted."""
    first, lo, hi = [0], 1, n - 1
    while len(first) < n:
        first.append(lo)
        lo += 1
        if len(first) < n:
            first.append(hi)
            hi -= 1
    return [(v + row) % n for v in first]


@dataclass(frozen=True)
class Block:
    name: str
    practice: bool
    order: str
    rest_s: float
    trials: tuple[dict, ...]


@dataclass(frozen=True)
class Study:
    """A validated protocol: participant-independent blocks and trials."""

    path: Path
    name: str
    description: str
    instructions: str
    dt: float
    order_seed: int
    virtual: dict
    blocks: tuple[Block, ...]
    virtual_dp: dict = None

    def trials_for(self, participant: str) -> list[TrialSpec]:
        """The participant's ordered session: practice and main blocks, as TrialSpecs."""
        if not participant or not isinstance(participant, str):
            raise ProtocolError("participant id must be a non-empty string")
        pnum = participant_number(participant)
        specs, seq = [], 0
        for b_index, block in enumerate(self.blocks):
            n = len(block.trials)
            if block.order == "random":
                rng = np.random.default_rng([self.order_seed, pnum, b_index])
                order = [int(i) for i in rng.permutation(n)]
            elif block.order == "latin":
                order = williams_row(n, pnum % n)
            else:
                order = list(range(n))
            for i in order:
                seq += 1
                specs.append(self._spec(block, block.trials[i], participant, seq))
        return specs

    def _spec(self, block: Block, t: dict, participant: str, seq: int):
        seed = t.get("seed", zlib.crc32(f"{self.name}/{t['name']}".encode()))
        if t["kind"] == "dp":
            return DPTrialSpec(
                study=self.name, participant=participant, block=block.name, sequence=seq,
                trial=t["name"], vessel=t["_vessel"], layout=t["_layout"],
                allocator=t["allocator"], weather=t["_weather"],
                duration_s=float(t["duration_s"]), run_in_s=float(t["run_in_s"]), dt=self.dt,
                seed=int(seed), sector_deg=t.get("sector_deg"), target=t["_target"],
                start_offset=t["_start_offset"], device=t["device"], practice=block.practice,
                feedback=bool(t["feedback"]), rest_s=block.rest_s,
                operator={"kind": "auto_dp", **(self.virtual_dp or {})})
        course = t["course_deg"]
        schedule = (((0.0, float(course) * DEG),) if not isinstance(course, list)
                    else tuple((float(a), float(b) * DEG) for a, b in course))
        return TrialSpec(
            study=self.name, participant=participant, block=block.name, sequence=seq,
            trial=t["name"], ship=t["_ship"], sea=t["_sea"], duration_s=float(t["duration_s"]),
            run_in_s=float(t["run_in_s"]), dt=self.dt, disturbance=t["disturbance"],
            seed=int(seed), multisine_band=tuple(float(v) for v in t["multisine_band"]),
            multisine_lines=t["multisine_lines"], course_schedule=schedule,
            rot_indicator=bool(t["rot_indicator"]), device=t["device"],
            practice=block.practice, feedback=bool(t["feedback"]), rest_s=block.rest_s,
            operator=dict(self.virtual),
        )


def _num(where: str, key: str, value, *, minimum=None, strict=False, integer=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ProtocolError(f"{where}: {key} must be a finite number, got {value!r}")
    if integer and not isinstance(value, int):
        raise ProtocolError(f"{where}: {key} must be an integer, got {value!r}")
    if minimum is not None and (value <= minimum if strict else value < minimum):
        raise ProtocolError(f"{where}: {key} must be {'>' if strict else '>='} {minimum}, "
                            f"got {value!r}")
    return value


def _unknown(where: str, table: dict, known: set) -> None:
    bad = sorted(set(table) - known)
    if bad:
        raise ProtocolError(f"{where}: unknown key(s) {bad}; known: {sorted(known)}")


def _require_name(where: str, table: dict) -> str:
    if not isinstance(table.get("name"), str) or not table["name"]:
        raise ProtocolError(f"{where}: missing key 'name'")
    return table["name"]


def _check_timing(where: str, t: dict) -> None:
    _require_name(where, t)
    duration = _num(where, "duration_s", t["duration_s"], minimum=0, strict=True)
    run_in = _num(where, "run_in_s", t["run_in_s"], minimum=0)
    if run_in >= duration:
        raise ProtocolError(f"{where}: run_in_s ({run_in}) must be shorter than "
                            f"duration_s ({duration})")
    if "seed" in t:
        _num(where, "seed", t["seed"], minimum=0, integer=True)


def _file_ref(ref, base: Path) -> str:
    """A shipped name as it is; a TOML path (or ``PATH#NAME``) relative to the protocol."""
    path, sep, name = str(ref).partition("#")
    return str(base / path) + sep + name if path.endswith(".toml") else str(ref)


def _pose(where: str, key: str, value) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise ProtocolError(f"{where}: {key} must be [north_m, east_m, heading_deg], got {value!r}")
    n, e, h = (_num(where, key, v) for v in value)
    return (float(n), float(e), float(h) * DEG)


def _check_dp_trial(where: str, t: dict, base: Path) -> dict:
    _unknown(where, t, DP_TRIAL_KEYS)
    _check_timing(where, t)
    if t["allocator"] not in ALLOCATORS:
        raise ProtocolError(f"{where}: allocator must be one of {list(ALLOCATORS)}, "
                            f"got {t['allocator']!r}")
    if t["device"] not in DP_DEVICES[:2]:
        raise ProtocolError(f"{where}: device must be one of {list(DP_DEVICES[:2])}, "
                            f"got {t['device']!r}")
    try:
        vessel = load_vessel(_file_ref(t["vessel"], base))
        layout = load_dp_layout(_file_ref(t["layout"], base))
        weather = load_weather(_file_ref(t["weather"], base))
        if "sector_deg" in t:
            sector = _num(where, "sector_deg", t["sector_deg"], minimum=0)
            if sector > 90:
                raise ProtocolError(f"{where}: sector_deg must be in [0, 90] deg, got {sector!r}")
            layout = layout.with_theta_max(sector * DEG)
        vessel.check_layout(layout)
        allocator_for(t["allocator"], layout)
    except (VesselError, LayoutError, AllocationError, ShipParamError) as exc:
        raise ProtocolError(f"{where}: {exc}") from None
    return dict(t, _vessel=vessel, _layout=layout, _weather=weather,
                _start_offset=_pose(where, "start_offset", t["start_offset"]),
                _target=_pose(where, "target", t["target"]))


def _check_trial(where: str, t: dict, base: Path) -> dict:
    _unknown(where, t, TRIAL_KEYS)
    _check_timing(where, t)
    if "ship" not in t:
        raise ProtocolError(f"{where}: missing key 'ship'")
    for key, allowed in (("disturbance", DISTURBANCE_KINDS), ("device", DEVICES[:3]),
                         ("multisine_lines", ("prime", "all"))):
        if t[key] not in allowed:
            raise ProtocolError(f"{where}: {key} must be one of {list(allowed)}, got {t[key]!r}")
    band = t["multisine_band"]
    if (not isinstance(band, list) or len(band) != 2
            or not all(isinstance(v, (int, float)) for v in band) or not 0 < band[0] < band[1]):
        raise ProtocolError(f"{where}: multisine_band must be [lo, hi] rad/s with 0 < lo < hi, "
                            f"got {band!r}")
    course = t["course_deg"]
    if isinstance(course, list):
        if not course or not all(isinstance(p, list) and len(p) == 2 for p in course):
            raise ProtocolError(f"{where}: course_deg schedule must be [[t_s, deg], ...]")
        times = [_num(where, "course_deg time", p[0], minimum=0) for p in course]
        for p in course:
            _num(where, "course_deg", p[1])
        if times[0] != 0 or times != sorted(times):
            raise ProtocolError(f"{where}: course_deg schedule must start at t = 0 and increase")
    else:
        _num(where, "course_deg", course)
    try:
        t = dict(t, _ship=load_ship(_file_ref(t["ship"], base)),
                 _sea=load_sea(_file_ref(t["sea"], base)))
    except (ShipParamError, SpectrumError) as exc:
        raise ProtocolError(f"{where}: {exc}") from None
    return t


def load_protocol(path: Path | str) -> Study:
    """Read and validate a protocol; every error names the file and the key."""
    path = Path(path)
    data = read_toml(path, "protocol", ProtocolError)
    where = f"protocol {str(path)!r}"
    _unknown(where, data, {"study", "defaults", "virtual", "virtual_dp", "block"})
    study = data.get("study", {})
    _unknown(f"{where} [study]", study, STUDY_KEYS)
    _require_name(f"{where} [study]", study)
    dt = _num(f"{where} [study]", "dt", study.get("dt", 0.05), minimum=0, strict=True)
    if dt > 1.0:
        raise ProtocolError(f"{where} [study]: dt must be <= 1 s, got {dt!r}")
    order_seed = _num(f"{where} [study]", "order_seed", study.get("order_seed", 0), minimum=0,
                      integer=True)
    defaults = data.get("defaults", {})
    _unknown(f"{where} [defaults]", defaults, (TRIAL_KEYS | DP_TRIAL_KEYS) - {"name"})
    virtual_dp = dict(data.get("virtual_dp", {}))
    _unknown(f"{where} [virtual_dp]", virtual_dp, VIRTUAL_DP_KEYS)
    for k, v in virtual_dp.items():
        if k == "wind_feedforward":
            if not isinstance(v, bool):
                raise ProtocolError(f"{where} [virtual_dp]: wind_feedforward must be true or "
                                    f"false, got {v!r}")
        else:
            _num(f"{where} [virtual_dp]", k, v, minimum=0, strict=True)
    virtual = dict(data.get("virtual", {"kind": "mcruer"}))
    _unknown(f"{where} [virtual]", virtual, VIRTUAL_KEYS)
    if virtual.get("kind", "mcruer") not in OPERATOR_KINDS:
        raise ProtocolError(f"{where} [virtual]: kind must be one of {list(OPERATOR_KINDS)}, "
                            f"got {virtual.get('kind')!r}")
    for k, v in virtual.items():
        if k == "weather_adjust":
            if v not in ("deadband", "backlash", "dualgain"):
                raise ProtocolError(f"{where} [virtual]: weather_adjust must be deadband, "
                                    f"backlash or dualgain, got {v!r}")
        elif k != "kind":
            _num(f"{where} [virtual]", k, v, minimum=0)
    virtual.setdefault("kind", "mcruer")
    blocks = data.get("block", [])
    if not isinstance(blocks, list) or not blocks:
        raise ProtocolError(f"{where}: no [[block]]")
    parsed = []
    for bi, b in enumerate(blocks, start=1):
        bwhere = f"{where} block[{bi}] {b.get('name', '?')!r}"
        _unknown(bwhere, b, BLOCK_KEYS)
        _require_name(bwhere, b)
        order = b.get("order", "fixed")
        if order not in ("fixed", "random", "latin"):
            raise ProtocolError(f"{bwhere}: order must be fixed, random or latin, got {order!r}")
        rest = _num(bwhere, "rest_s", b.get("rest_s", 0.0), minimum=0)
        trials = b.get("trial", [])
        if not isinstance(trials, list) or not trials:
            raise ProtocolError(f"{bwhere}: no [[block.trial]]")
        checked = []
        for ti, t in enumerate(trials, start=1):
            twhere = f"{bwhere} trial[{ti}] {t.get('name', '?')!r}"
            checked.append(_checked_trial(twhere, t, defaults, path.parent))
        names = [t["name"] for t in checked]
        if len(set(names)) != len(names):
            raise ProtocolError(f"{bwhere}: trial names repeat: {names}")
        parsed.append(Block(b["name"], bool(b.get("practice", False)), order, float(rest),
                            tuple(checked)))
    return Study(path, study["name"], str(study.get("description", "")),
                 str(study.get("instructions", "")), float(dt), int(order_seed), virtual,
                 tuple(parsed), virtual_dp)


def _checked_trial(where: str, t: dict, defaults: dict, base: Path) -> dict:
    """One trial with the defaults of its kind filled in, validated and resolved."""
    kind = t.get("kind", defaults.get("kind", "course"))
    if kind not in TRIAL_KINDS:
        raise ProtocolError(f"{where}: kind must be one of {list(TRIAL_KINDS)}, got {kind!r}")
    keys, base_defaults, check = ((DP_TRIAL_KEYS, DP_TRIAL_DEFAULTS, _check_dp_trial)
                                  if kind == "dp" else (TRIAL_KEYS, TRIAL_DEFAULTS, _check_trial))
    own = {k: v for k, v in defaults.items() if k in keys}
    return check(where, {**base_defaults, **own, **t, "kind": kind}, base)
