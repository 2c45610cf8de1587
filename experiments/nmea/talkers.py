"""Which talker (the two letters after ``$``) each sentence is sent with, per target.

A talker names the kind of device that sends a sentence (IEC 61162-1). Receivers differ in
what they accept: chart plotters and bridge software (OpenCPN) read any talker, but gpsd
3.22's packet layer silently drops sentences whose talker it does not know. Measured here
with gpsd 3.22 on a UDP source (``tests/test_nmea.py::test_gpsd_reads_the_default_talkers``):
``HE`` (gyro), ``AG`` (autopilot) and ``VW`` (speed log) are dropped; ``GP``, ``II``,
``IN``, ``TI``, ``WI`` and ``HC`` come through, and ``$IIHDT`` gives gpsd's ATT heading.

Two profiles:

- ``integrated`` (the default): the simulator as an integrated bridge system, ``II``
  (integrated instrumentation) for heading, rudder, autopilot data, speed log and thrusters,
  ``TI`` for the rate of turn, ``GP`` for the position, ``WI`` for the wind. Every one is a
  standard talker and gpsd accepts them all.
- ``devices``: one talker per instrument, as separate sensors on a ship's network would
  send (``HE`` HDT, ``TI`` ROT, ``II`` RSA, ``AG`` HTD, ``GP`` position, ``VW`` VHW,
  ``WI`` MWV, ``II`` TRD); gpsd drops HDT, HTD and VHW of this profile.

A target chooses with its query: ``udp://HOST:PORT?talkers=devices``, and any sentence can
be given its own talker, ``udp://HOST:PORT?HDT=HE&VHW=VW`` (on top of the profile).
"""

from __future__ import annotations

from .sentences import checksum

__all__ = ["PROFILES", "DEFAULT_PROFILE", "FORMATTERS", "talker_map", "retalk"]

PROFILES: dict[str, dict[str, str]] = {
    "integrated": {"HDT": "II", "ROT": "TI", "RSA": "II", "HTD": "II", "GGA": "GP",
                   "RMC": "GP", "GLL": "GP", "VHW": "II", "MWV": "WI", "TRD": "II"},
    "devices": {"HDT": "HE", "ROT": "TI", "RSA": "II", "HTD": "AG", "GGA": "GP",
                "RMC": "GP", "GLL": "GP", "VHW": "VW", "MWV": "WI", "TRD": "II"},
}
DEFAULT_PROFILE = "integrated"
FORMATTERS = tuple(PROFILES[DEFAULT_PROFILE])
"""The sentences sent (each profile names a talker for every one)."""


def talker_map(query: dict[str, str]) -> dict[str, str]:
    """The formatter -> talker map a target's query asks for (``talkers=PROFILE`` and
    ``FORMATTER=TT`` entries); anything else is refused with what is allowed."""
    query = dict(query)
    profile = query.pop("talkers", DEFAULT_PROFILE)
    if profile not in PROFILES:
        raise ValueError(f"NMEA talkers={profile!r} is not a profile; use one of "
                         f"{', '.join(PROFILES)}")
    out = dict(PROFILES[profile])
    for key, talker in query.items():
        formatter = key.upper()
        if formatter not in FORMATTERS:
            raise ValueError(f"NMEA target option {key!r} is neither talkers= nor a sentence "
                             f"sent ({', '.join(FORMATTERS)})")
        if not (len(talker) == 2 and talker.isalpha() and talker.isupper()):
            raise ValueError(f"NMEA talker for {formatter} must be two upper-case letters, "
                             f"got {talker!r}")
        out[formatter] = talker
    return out


def retalk(text: str, talker: str) -> str:
    """The same sentence sent by ``talker``: the two letters after ``$`` replaced and the
    checksum recomputed (the fields are untouched)."""
    if text[1:3] == talker:
        return text
    body = talker + text[3:text.index("*")]
    return f"${body}*{checksum(body)}\r\n"
