"""Study protocols (TOML): blocks of trials, ordered per participant, reproducibly.

Schema (see ``experiments/data/default_protocol.toml`` for a commented example)::

    [study]      name, description, instructions, dt (s), order_seed
    [defaults]   any trial key, applied to every trial unless the trial sets it
    [virtual]    the virtual helmsman for headless runs: kind = pd | mcruer |
                 autopilot, and its parameters in SI (Kp, TD, TL, TI, tau, TN,
                 remnant_rms_deg, remnant_omega); an autopilot may add
                 weather_adjust = deadband | backlash | dualgain, wa_width_deg, wa_low_gain
    [[block]]    name, practice (bool), order = fixed | random | latin, rest_s
    [[block.trial]]  name, ship, sea, disturbance = random | multisine | none, seed,
                 multisine_band = [lo, hi] (rad/s), multisine_lines = prime | all,
                 duration_s, run_in_s, course_deg (a number, or [[t_s, deg], ...]),
                 rot_indicator, device = keyboard | joystick | mouse, feedback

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

from sim.catalog_files import read_toml
from sim.controllers import OPERATOR_KINDS
from sim.presets import load_ship
from sim.sea import load_sea
from sim.ship import DEG, ShipParamError
from sim.spectra import SpectrumError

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
TRIAL_KEYS = {"name", "ship", "sea", "disturbance", "seed", "multisine_band", "multisine_lines",
              "duration_s", "run_in_s", "course_deg", "rot_indicator", "device", "feedback"}
VIRTUAL_KEYS = {"kind", "Kp", "TD", "TL", "TI", "tau", "TN", "remnant_rms_deg", "remnant_omega",
                "margin_deg", "weather_adjust", "wa_width_deg", "wa_low_gain"}
TRIAL_DEFAULTS = {"sea": "calm", "disturbance": "random", "multisine_band": [0.01, 1.0],
                  "multisine_lines": "prime", "duration_s": 300.0, "run_in_s": 30.0,
                  "course_deg": 0.0, "rot_indicator": True, "device": "keyboard",
                  "feedback": False}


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

    def _spec(self, block: Block, t: dict, participant: str, seq: int) -> TrialSpec:
        course = t["course_deg"]
        schedule = (((0.0, float(course) * DEG),) if not isinstance(course, list)
                    else tuple((float(a), float(b) * DEG) for a, b in course))
        seed = t.get("seed", zlib.crc32(f"{self.name}/{t['name']}".encode()))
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


def _check_trial(where: str, t: dict, base: Path) -> dict:
    _unknown(where, t, TRIAL_KEYS)
    _require_name(where, t)
    if "ship" not in t:
        raise ProtocolError(f"{where}: missing key 'ship'")
    duration = _num(where, "duration_s", t["duration_s"], minimum=0, strict=True)
    run_in = _num(where, "run_in_s", t["run_in_s"], minimum=0)
    if run_in >= duration:
        raise ProtocolError(f"{where}: run_in_s ({run_in}) must be shorter than "
                            f"duration_s ({duration})")
    for key, allowed in (("disturbance", DISTURBANCE_KINDS), ("device", DEVICES[:3]),
                         ("multisine_lines", ("prime", "all"))):
        if t[key] not in allowed:
            raise ProtocolError(f"{where}: {key} must be one of {list(allowed)}, got {t[key]!r}")
    if "seed" in t:
        _num(where, "seed", t["seed"], minimum=0, integer=True)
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
        ship_ref = t["ship"] if not str(t["ship"]).endswith(".toml") else str(base / t["ship"])
        sea_ref = t["sea"] if not str(t["sea"]).endswith(".toml") else str(base / t["sea"])
        t = dict(t, _ship=load_ship(ship_ref), _sea=load_sea(sea_ref))
    except (ShipParamError, SpectrumError) as exc:
        raise ProtocolError(f"{where}: {exc}") from None
    return t


def load_protocol(path: Path | str) -> Study:
    """Read and validate a protocol; every error names the file and the key."""
    path = Path(path)
    data = read_toml(path, "protocol", ProtocolError)
    where = f"protocol {str(path)!r}"
    _unknown(where, data, {"study", "defaults", "virtual", "block"})
    study = data.get("study", {})
    _unknown(f"{where} [study]", study, STUDY_KEYS)
    _require_name(f"{where} [study]", study)
    dt = _num(f"{where} [study]", "dt", study.get("dt", 0.05), minimum=0, strict=True)
    if dt > 1.0:
        raise ProtocolError(f"{where} [study]: dt must be <= 1 s, got {dt!r}")
    order_seed = _num(f"{where} [study]", "order_seed", study.get("order_seed", 0), minimum=0,
                      integer=True)
    defaults = data.get("defaults", {})
    _unknown(f"{where} [defaults]", defaults, TRIAL_KEYS - {"name"})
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
            checked.append(_check_trial(twhere, {**TRIAL_DEFAULTS, **defaults, **t}, path.parent))
        names = [t["name"] for t in checked]
        if len(set(names)) != len(names):
            raise ProtocolError(f"{bwhere}: trial names repeat: {names}")
        parsed.append(Block(b["name"], bool(b.get("practice", False)), order, float(rest),
                            tuple(checked)))
    return Study(path, study["name"], str(study.get("description", "")),
                 str(study.get("instructions", "")), float(dt), int(order_seed), virtual,
                 tuple(parsed))
