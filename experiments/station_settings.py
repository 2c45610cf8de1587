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
- ``questionnaires`` (``[]``): after every trial of a main block, any of ``"tlx"``
  (NASA-TLX, six 0-100 scales) and ``"handling"`` (a Cooper-Harper-style
  handling-qualities rating, 1-10); practice blocks ask none, and a ``[[block]]`` can
  set its own ``questionnaires`` list (``[]`` for none) over this default;
  ``tlx_pairwise`` (false) adds the 15 pairwise comparisons for weighted TLX;
- ``participant_form`` (``[]``): asked once per participant before the instructions,
  any of ``"age_band"``, ``"sea_experience"``, ``"handedness"``, ``"note"``; every item may
  be skipped; the answers are stored per participant (``PARTICIPANT/participant.json``),
  not in trial logs;
- ``nmea`` (``[]``): NMEA 0183 targets ``"udp://HOST:PORT"`` the station sends to while a
  trial runs (experiments.nmea), with ``nmea_heading_hz`` (10), ``nmea_position_hz`` (1)
  and ``nmea_origin`` (``[34.20, 132.40]``, deg); ``trial --nmea`` overrides them.
"""

from __future__ import annotations

from dataclasses import dataclass

from .checks import ProtocolError, boolean, number, unknown_keys

__all__ = ["StationSettings", "parse_station", "names_from", "QUESTIONNAIRES", "FORM_ITEMS"]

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
    nmea: tuple[str, ...] = ()
    nmea_heading_hz: float = 10.0
    nmea_position_hz: float = 1.0
    nmea_origin: tuple[float, float] = (34.20, 132.40)

    def nmea_settings(self):
        """experiments.nmea settings of this station, or None (no targets)."""
        from .nmea import settings_from

        return settings_from(self.nmea, self.nmea_heading_hz, self.nmea_position_hz,
                             self.nmea_origin)

    def plays(self, cue: str) -> bool:
        """Whether the cue ``countdown | start_end | course_change | gear_hum`` sounds."""
        return self.sound and getattr(self, f"sound_{cue}")


def names_from(where: str, key: str, value, allowed) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(v in allowed for v in value) \
            or len(set(value)) != len(value):
        raise ProtocolError(f"{where}: {key} must be a list of distinct names from "
                            f"{list(allowed)}, got {value!r}")
    return tuple(value)


def parse_station(table: dict | None, where: str) -> StationSettings:
    """The typed settings of a ``[station]`` table (ProtocolError naming the key)."""
    t = dict(table or {})
    keys = {"rot_scale_degpm", "course_change_warning_s", "questionnaires", "tlx_pairwise",
            "participant_form", "nmea", "nmea_heading_hz", "nmea_position_hz", "nmea_origin",
            *_SOUNDS}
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
        out["questionnaires"] = names_from(where, "questionnaires", t["questionnaires"],
                                       QUESTIONNAIRES)
    if "participant_form" in t:
        out["participant_form"] = names_from(where, "participant_form", t["participant_form"],
                                         FORM_ITEMS)
    if "nmea" in t:
        from .nmea.output import parse_target

        if not isinstance(t["nmea"], list) or not all(isinstance(v, str) for v in t["nmea"]):
            raise ProtocolError(f"{where}: nmea must be a list of \"udp://HOST:PORT\" strings, "
                                f"got {t['nmea']!r}")
        for v in t["nmea"]:
            try:
                parse_target(v)
            except ValueError as exc:
                raise ProtocolError(f"{where}: {exc}") from None
        out["nmea"] = tuple(t["nmea"])
    for k in ("nmea_heading_hz", "nmea_position_hz"):
        if k in t:
            v = number(where, k, t[k], minimum=0, strict=True)
            if v > 50:
                raise ProtocolError(f"{where}: {k} must be at most 50 Hz, got {v!r}")
            out[k] = float(v)
    if "nmea_origin" in t:
        o = t["nmea_origin"]
        if not (isinstance(o, list) and len(o) == 2 and all(isinstance(v, (int, float)) and
                                                             not isinstance(v, bool) for v in o)
                and -85 <= o[0] <= 85 and -180 <= o[1] <= 180):
            raise ProtocolError(f"{where}: nmea_origin must be [lat, lon] in degrees "
                                f"(|lat| <= 85), got {o!r}")
        out["nmea_origin"] = (float(o[0]), float(o[1]))
    return StationSettings(**out)
