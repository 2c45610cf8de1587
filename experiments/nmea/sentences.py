"""NMEA 0183 (IEC 61162-1) sentences, as text: fields, checksum, the 82-character limit.

A sentence is ``$`` + talker (2 letters) + formatter (3 letters) + ``,``-separated
fields + ``*`` + checksum + CR LF; the checksum is the XOR of every character between
``$`` and ``*``, as two upper-case hex digits; at most 82 characters including ``$``
and CR LF. Signs follow the standard: ROT and RSA negative = bow turning / rudder to
port.

Formatters used (all standard IEC 61162-1):

| formatter | fields written |
| --- | --- |
| HDT | heading true (deg), ``T`` |
| ROT | rate of turn (deg/min), status ``A`` valid / ``V`` invalid |
| RSA | starboard (or single) rudder angle (deg), status; port rudder empty |
| HTD | heading/track control data: override ``V``, commanded rudder angle and direction ``L``/``R``, steering mode ``M`` manual, turn mode ``N``, rudder limit, off-heading limit, -, -, heading to steer (the ordered course), -, -, heading reference ``T``, rudder status, off-heading status, off-track status ``V``, vessel heading |
| GGA | UTC, latitude, N/S, longitude, E/W, quality ``8`` (simulation mode), satellites 12, HDOP 1.0, altitude 0 M, geoid 0 M |
| RMC | UTC, ``A``, latitude, N/S, longitude, E/W, SOG (kn), COG (deg true), date, -, -, mode ``S`` (simulator) |
| GLL | latitude, N/S, longitude, E/W, UTC, ``A``, mode ``S`` |
| VHW | heading true, ``T``, -, ``M``, speed through water (kn), ``N``, (km/h), ``K`` |
| MWV | wind angle relative to the bow (deg), ``R``, wind speed, ``M`` (m/s), ``A`` |
| TRD | thruster response: number, RPM response (% of maximum, ``P``), pitch -, ``V``, azimuth response (deg) |
"""

from __future__ import annotations

import math
from datetime import datetime, timedelta, timezone

__all__ = ["MAX_CHARS", "SentenceError", "checksum", "sentence", "hdt", "rot", "rsa", "htd",
           "gga", "rmc", "gll", "vhw", "mwv", "trd", "utc_fields"]

MAX_CHARS = 82
"""Longest sentence, ``$`` to LF inclusive (IEC 61162-1)."""
KNOTS_PER_MPS = 3600.0 / 1852.0


class SentenceError(ValueError):
    """A sentence could not be formed (bad talker, too long)."""


def checksum(body: str) -> str:
    """XOR of the characters of ``body`` (between ``$`` and ``*``), two hex digits."""
    c = 0
    for ch in body.encode("ascii"):
        c ^= ch
    return f"{c:02X}"


def _field(v, fmt: str) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return ""
    return format(v, fmt) if fmt else str(v)


def sentence(talker: str, formatter: str, fields: list) -> str:
    """``$TTFFF,f1,...,fn*HH\\r\\n`` with the fields as given (strings or numbers)."""
    if not (len(talker) == 2 and talker.isalpha() and talker.isupper()):
        raise SentenceError(f"talker must be two upper-case letters, got {talker!r}")
    body = talker + formatter + "," + ",".join("" if f is None else str(f) for f in fields)
    text = f"${body}*{checksum(body)}\r\n"
    if len(text) > MAX_CHARS:
        raise SentenceError(f"{formatter} sentence is {len(text)} characters, over {MAX_CHARS}")
    return text


def _deg360(deg: float) -> float:
    d = deg % 360.0
    return 0.0 if round(d, 1) >= 360.0 else d


def hdt(talker: str, heading_deg: float) -> str:
    return sentence(talker, "HDT", [_field(_deg360(heading_deg), ".1f"), "T"])


def rot(talker: str, rate_deg_min: float, valid: bool = True) -> str:
    return sentence(talker, "ROT", [_field(rate_deg_min, ".1f"), "A" if valid else "V"])


def rsa(talker: str, rudder_deg: float) -> str:
    ok = math.isfinite(rudder_deg)
    return sentence(talker, "RSA", [_field(rudder_deg, ".1f"), "A" if ok else "V", "", ""])


def htd(talker: str, *, commanded_rudder_deg: float, course_deg: float, heading_deg: float,
        rudder_limit_deg: float, off_heading_limit_deg: float, rudder_at_limit: bool,
        off_heading: bool) -> str:
    direction = "R" if commanded_rudder_deg >= 0 else "L"
    return sentence(talker, "HTD", [
        "V", _field(abs(commanded_rudder_deg), ".1f"), direction, "M", "N",
        _field(rudder_limit_deg, ".1f"), _field(off_heading_limit_deg, ".1f"), "", "",
        _field(_deg360(course_deg), ".1f"), "", "", "T",
        "V" if rudder_at_limit else "A", "V" if off_heading else "A", "V",
        _field(_deg360(heading_deg), ".1f")])


def utc_fields(epoch: datetime, t_s: float) -> tuple[str, str]:
    """(hhmmss.ss, ddmmyy) of ``epoch`` + ``t_s`` seconds of simulation time."""
    when = epoch.astimezone(timezone.utc) + timedelta(seconds=t_s)
    return when.strftime("%H%M%S.") + f"{when.microsecond // 10000:02d}", when.strftime("%d%m%y")


def _degrees_minutes(value: float, digits: int, positive: str, negative: str) -> tuple[str, str]:
    """ddmm.mmmmm (or dddmm.mmmmm) and the hemisphere letter."""
    a = abs(value)
    d = int(a)
    m = (a - d) * 60.0
    if round(m, 5) >= 60.0:
        d, m = d + 1, 0.0
    return f"{d:0{digits}d}{m:08.5f}", positive if value >= 0 else negative


def _lat(lat: float) -> tuple[str, str]:
    return _degrees_minutes(lat, 2, "N", "S")


def _lon(lon: float) -> tuple[str, str]:
    return _degrees_minutes(lon, 3, "E", "W")


def gga(talker: str, epoch: datetime, t_s: float, lat: float, lon: float) -> str:
    hms, _ = utc_fields(epoch, t_s)
    return sentence(talker, "GGA", [hms, *_lat(lat), *_lon(lon), "8", "12", "1.0", "0.0", "M",
                                    "0.0", "M", "", ""])


def rmc(talker: str, epoch: datetime, t_s: float, lat: float, lon: float, sog_mps: float,
        cog_deg: float) -> str:
    hms, date = utc_fields(epoch, t_s)
    return sentence(talker, "RMC", [hms, "A", *_lat(lat), *_lon(lon),
                                    _field(sog_mps * KNOTS_PER_MPS, ".2f"),
                                    _field(_deg360(cog_deg), ".1f"), date, "", "", "S"])


def gll(talker: str, epoch: datetime, t_s: float, lat: float, lon: float) -> str:
    hms, _ = utc_fields(epoch, t_s)
    return sentence(talker, "GLL", [*_lat(lat), *_lon(lon), hms, "A", "S"])


def vhw(talker: str, heading_deg: float, speed_mps: float) -> str:
    return sentence(talker, "VHW", [_field(_deg360(heading_deg), ".1f"), "T", "", "M",
                                    _field(speed_mps * KNOTS_PER_MPS, ".2f"), "N",
                                    _field(speed_mps * 3.6, ".2f"), "K"])


def mwv(talker: str, angle_deg: float, speed_mps: float) -> str:
    return sentence(talker, "MWV", [_field(_deg360(angle_deg), ".1f"), "R",
                                    _field(speed_mps, ".1f"), "M", "A"])


def trd(talker: str, number: int, rpm_percent: float, azimuth_deg: float) -> str:
    return sentence(talker, "TRD", [str(number), _field(rpm_percent, ".1f"), "P", "", "V",
                                    _field(_deg360(azimuth_deg), ".1f")])
