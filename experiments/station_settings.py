"""The protocol's ``[station]`` table: how the volunteer's station looks, sounds and
asks, for the whole study (instrument sets per trial are the course trial's
``instruments`` key, so they can be experimental conditions).

Keys (all optional):

- ``rot_scale_degpm`` (60): the rate-of-turn indicator's full scale, deg/min, the same for
  every ship of the study, so bar lengths compare across conditions;
- ``course_change_warning_s`` (10): how long before a scheduled course change the
  station announces it;
- ``sound`` (true) and ``sound_countdown``, ``sound_start_end``, ``sound_course_change``
  (true), ``sound_gear_hum`` (false): the synthesised cues (ui.sound);
- ``questionnaires`` (``[]``): after every trial, any of ``"tlx"`` (NASA-TLX, six 0-100
  scales) and ``"handling"`` (a Cooper-Harper-style handling-qualities rating, 1-10);
  ``tlx_pairwise`` (false) adds the 15 pairwise comparisons for weighted TLX;
- ``participant_form`` (``[]``): asked once per participant before the instructions,
  any of ``"age_band"``, ``"sea_experience"``, ``"handedness"``, ``"note"``; every item may
  be skipped; the answers are stored per participant (``PARTICIPANT/participant.json``),
  not in trial logs.
"""

from __future__ import annotations

from dataclasses import dataclass

from .checks import ProtocolError, boolean, number, unknown_keys

__all__ = ["StationSettings", "parse_station", "QUESTIONNAIRES", "FORM_ITEMS"]

QUESTIONNAIRES = ("tlx", "handling")
FORM_ITEMS = ("age_band", "sea_experience", "handedness", "note")
_SOUNDS = ("sound", "sound_countdown", "sound_start_end", "sound_course_change", "sound_gear_hum")


@dataclass(frozen=True)
class StationSettings:
    rot_scale_degpm: float = 60.0
    course_change_warning_s: float = 10.0
    sound: bool = True
    sound_countdown: bool = True
    sound_start_end: bool = True
    sound_course_change: bool = True
    sound_gear_hum: bool = False
    questionnaires: tuple[str, ...] = ()
    tlx_pairwise: bool = False
    participant_form: tuple[str, ...] = ()

    def plays(self, cue: str) -> bool:
        """Whether the cue ``countdown | start_end | course_change | gear_hum`` sounds."""
        return self.sound and getattr(self, f"sound_{cue}")


def _names(where: str, key: str, value, allowed) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(v in allowed for v in value) \
            or len(set(value)) != len(value):
        raise ProtocolError(f"{where}: {key} must be a list of distinct names from "
                            f"{list(allowed)}, got {value!r}")
    return tuple(value)


def parse_station(table: dict | None, where: str) -> StationSettings:
    """The typed settings of a ``[station]`` table (ProtocolError naming the key)."""
    t = dict(table or {})
    keys = {"rot_scale_degpm", "course_change_warning_s", "questionnaires", "tlx_pairwise",
            "participant_form", *_SOUNDS}
    unknown_keys(where, t, keys)
    out = {}
    if "rot_scale_degpm" in t:
        v = number(where, "rot_scale_degpm", t["rot_scale_degpm"], minimum=1)
        if v > 3600:
            raise ProtocolError(f"{where}: rot_scale_degpm must be at most 3600, got {v!r}")
        out["rot_scale_degpm"] = float(v)
    if "course_change_warning_s" in t:
        out["course_change_warning_s"] = float(number(where, "course_change_warning_s",
                                                      t["course_change_warning_s"], minimum=0))
    for k in (*_SOUNDS, "tlx_pairwise"):
        if k in t:
            out[k] = boolean(where, k, t[k])
    if "questionnaires" in t:
        out["questionnaires"] = _names(where, "questionnaires", t["questionnaires"],
                                       QUESTIONNAIRES)
    if "participant_form" in t:
        out["participant_form"] = _names(where, "participant_form", t["participant_form"],
                                         FORM_ITEMS)
    return StationSettings(**out)
