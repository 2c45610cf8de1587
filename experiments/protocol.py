"""Study protocols (TOML): blocks of trials, ordered per participant, reproducibly.

Schema (see ``experiments/data/default_protocol.toml`` for a commented example)::

    [study]      name, description, instructions, dt (s), order_seed
    [defaults]   any trial key, applied to every trial unless the trial sets it
    [virtual]    the virtual helmsman for headless runs: kind = pd | mcruer |
                 autopilot, and its parameters in SI (Kp, TD, TL, TI, tau, TN,
                 remnant_rms_deg, remnant_omega); an autopilot may add
                 weather_adjust = deadband | backlash | dualgain, wa_width_deg, wa_low_gain
    [[block]]    name, practice (bool), order = fixed | random | latin, rest_s,
                 questionnaires (list; default: [station]'s for a main block, none
                 for a practice block)
    [station]    the volunteer's station: instrument scale, sounds, questionnaires,
                 participant form (experiments.station_settings)
    [virtual_dp] the automatic DP controller for headless DP trials: omega_n
                 (rad/s), zeta, wind_feedforward, wind_filter_s (sim.dp.controller.DPController)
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
such as duration_s, to both). Ships and seas are names from shipdata.ships and
shipdata.seas, vessels, layouts and weather from shipdata.dp, or TOML paths
(relative to the protocol file). Which keys a trial of each kind takes, and its
virtual-operator table, come from its kind (experiments.kinds).

Ordering per participant (seeded, reproducible): ``random`` shuffles a block with
``numpy.random.default_rng([order_seed, participant_number, block_index])``;
``latin`` uses row (participant_number mod n) of a Williams-balanced Latin square
(each trial precedes every other equally often for even n). The participant number
is the integer in the participant id (``P007`` -> 7), or a CRC32 of the id.

A trial without a ``seed`` gets one from a CRC32 of study and trial name, so every
participant meets the same disturbance in the same trial.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from shiphandling.shipdata.toml_files import read_toml
from shiphandling.sim.core import DEFAULT_DT
from shiphandling.specs.identity import (
    MAX_DT,
    MIN_DT,
    SpecError,
    check_participant,
    normalize_participant,
    participant_number,
)

from . import kinds
from .checks import ProtocolError, boolean, check_timing, number, require_name, unknown_keys
from .station_settings import QUESTIONNAIRES, StationSettings, names_from, parse_station

__all__ = ["ProtocolError", "Study", "load_protocol", "DEFAULT_PROTOCOL", "participant_number",
           "williams_row"]


def DEFAULT_PROTOCOL() -> Path:  # noqa: N802 - a path, resolved lazily
    """The shipped default protocol (what ``make run`` uses)."""
    return Path(str(resources.files("shiphandling.experiments") / "data" / "default_protocol.toml"))


STUDY_KEYS = {"name", "description", "instructions", "dt", "order_seed"}
VALIDATION_PARTICIPANT = "protocol-check"
"""The participant id a protocol is checked with when loaded (every spec is built)."""
BLOCK_KEYS = {"name", "practice", "order", "rest_s", "trial", "questionnaires"}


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
    trials: tuple  # of experiments.kinds.CheckedTrial
    questionnaires: tuple[str, ...] | None = None
    """Asked after each of the block's trials; None: ``[station] questionnaires`` for a
    main block, none for a practice block."""


@dataclass(frozen=True)
class Study:
    """A validated protocol: participant-independent blocks and trials, and each
    kind's parsed virtual operator (``virtual``, by kind name)."""

    path: Path
    name: str
    description: str
    instructions: str
    dt: float
    order_seed: int
    virtual: dict
    blocks: tuple[Block, ...]
    station: StationSettings = StationSettings()

    def questionnaires_for(self, spec) -> tuple[str, ...]:
        """The questionnaires asked after trial ``spec``: its block's ``questionnaires``
        if given, else the station's for a main block and none for a practice block."""
        block = next((b for b in self.blocks if b.name == spec.block), None)
        if block is not None and block.questionnaires is not None:
            return block.questionnaires
        return () if spec.practice else self.station.questionnaires

    def trials_for(self, participant: str) -> list:
        """The participant's ordered session: practice and main blocks, as typed specs
        (the id normalized first: specs.identity.normalize_participant)."""
        participant = normalize_participant(participant)
        try:
            check_participant(participant)
        except SpecError as exc:
            raise ProtocolError(str(exc)) from None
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

    def _spec(self, block: Block, checked, participant: str, seq: int):
        t = checked.table
        seed = t.get("seed", zlib.crc32(f"{self.name}/{t['name']}".encode()))
        kind = kinds.get(t["kind"])
        try:
            return kind.build_spec(kinds.SpecContext(
                self.name, participant, block.name, block.practice, block.rest_s, seq, t, seed,
                self.dt, self.virtual.get(kind.name), checked.resolved))
        except SpecError as exc:
            raise ProtocolError(f"protocol {str(self.path)!r} block {block.name!r} trial "
                                f"{t['name']!r}: {exc}") from None


def load_protocol(path: Path | str) -> Study:
    """Read and validate a protocol; every error names the file and the key."""
    path = Path(path)
    data = read_toml(path, "protocol", ProtocolError)
    where = f"protocol {str(path)!r}"
    sections = {k.virtual_section: k for k in kinds.kinds() if k.virtual_section}
    unknown_keys(where, data, {"study", "defaults", "block", "station", *sections})
    study = data.get("study", {})
    unknown_keys(f"{where} [study]", study, STUDY_KEYS)
    require_name(f"{where} [study]", study)
    dt = number(f"{where} [study]", "dt", study.get("dt", DEFAULT_DT), minimum=0, strict=True)
    if not MIN_DT <= dt <= MAX_DT:
        raise ProtocolError(f"{where} [study]: dt must be between {MIN_DT:g} and {MAX_DT:g} s, "
                            f"got {dt!r}")
    order_seed = number(f"{where} [study]", "order_seed", study.get("order_seed", 0), minimum=0,
                        integer=True)
    defaults = data.get("defaults", {})
    unknown_keys(f"{where} [defaults]", defaults,
                 {"kind"} | set().union(*(k.protocol_keys for k in kinds.kinds())))
    virtual = {k.name: k.parse_virtual(data.get(section), f"{where} [{section}]")
               for section, k in sections.items()}
    station = parse_station(data.get("station"), f"{where} [station]")
    blocks = data.get("block", [])
    if not isinstance(blocks, list) or not blocks:
        raise ProtocolError(f"{where}: no [[block]]")
    parsed = []
    for bi, b in enumerate(blocks, start=1):
        bwhere = f"{where} block[{bi}] {b.get('name', '?')!r}"
        unknown_keys(bwhere, b, BLOCK_KEYS)
        require_name(bwhere, b)
        order = b.get("order", "fixed")
        if order not in ("fixed", "random", "latin"):
            raise ProtocolError(f"{bwhere}: order must be fixed, random or latin, got {order!r}")
        rest = number(bwhere, "rest_s", b.get("rest_s", 0.0), minimum=0)
        practice = boolean(bwhere, "practice", b.get("practice", False))
        trials = b.get("trial", [])
        if not isinstance(trials, list) or not trials:
            raise ProtocolError(f"{bwhere}: no [[block.trial]]")
        checked = []
        for ti, t in enumerate(trials, start=1):
            twhere = f"{bwhere} trial[{ti}] {t.get('name', '?')!r}"
            checked.append(_checked_trial(twhere, t, defaults, path.parent))
        names = [t.table["name"] for t in checked]
        if len(set(names)) != len(names):
            raise ProtocolError(f"{bwhere}: trial names repeat: {names}")
        asked = None
        if "questionnaires" in b:
            asked = names_from(bwhere, "questionnaires", b["questionnaires"], QUESTIONNAIRES)
        parsed.append(Block(b["name"], practice, order, float(rest), tuple(checked), asked))
    out = Study(path, study["name"], str(study.get("description", "")),
                str(study.get("instructions", "")), float(dt), int(order_seed), virtual,
                tuple(parsed), station)
    out.trials_for(VALIDATION_PARTICIPANT)   # every trial's spec builds (ranges, bounds)
    return out


def _checked_trial(where: str, t: dict, defaults: dict, base: Path) -> kinds.CheckedTrial:
    """One trial with the defaults of its kind filled in, validated and resolved."""
    name = t.get("kind", defaults.get("kind", kinds.DEFAULT_KIND))
    try:
        kind = kinds.get(name)
    except kinds.UnknownKind:
        raise ProtocolError(f"{where}: kind must be one of {kinds.names()}, got {name!r}") from None
    keys = kind.protocol_keys | {"name", "kind"}
    own = {k: v for k, v in defaults.items() if k in keys}
    table = {**kind.protocol_defaults, **own, **t, "kind": name}
    unknown_keys(where, t, keys)
    check_timing(where, table)
    checked = kind.check_trial(where, table, base)
    return checked if isinstance(checked, kinds.CheckedTrial) else kinds.CheckedTrial(checked)
