"""Sending NMEA sentences over UDP without ever blocking the simulation.

Targets are ``udp://HOST:PORT`` (several allowed); a broadcast address
(``udp://255.255.255.255:10110``, or any HOST ending in ``.255``) switches
SO_BROADCAST on. The sockets are non-blocking; a unicast target's is connected, so
that the ICMP "port unreachable" of a closed port comes back as an error on a later
send (an unconnected socket never hears it: a closed port was reported as 0 failed). A
full send buffer, an unreachable host or a closed port is counted (``dropped``,
``errors``) and reported at the end, never raised into the trial.

A target's query chooses the talkers it is sent (``talkers.py``):
``udp://HOST:PORT?talkers=devices`` or ``udp://HOST:PORT?HDT=HE``; without one, the
``integrated`` profile, which gpsd and bridge software both accept.
"""

from __future__ import annotations

import errno
import socket
from dataclasses import dataclass, field
from urllib.parse import parse_qsl, urlencode, urlsplit

from .talkers import PROFILES, retalk, talker_map

__all__ = ["NmeaTarget", "parse_target", "UdpSender"]


@dataclass(frozen=True)
class NmeaTarget:
    host: str
    port: int
    options: tuple[tuple[str, str], ...] = ()
    """The target's query as given (``talkers=...``, ``HDT=HE``), in order."""

    def __post_init__(self):
        object.__setattr__(self, "_talkers", talker_map(dict(self.options)))

    @property
    def broadcast(self) -> bool:
        return self.host == "<broadcast>" or self.host.endswith(".255")

    @property
    def talkers(self) -> dict[str, str]:
        """Formatter -> talker for this target."""
        return dict(self._talkers)

    def as_sent_to(self, text: str) -> str:
        """``text`` (built with the default profile's talker) with this target's talker."""
        talker = self._talkers.get(text[3:6])
        return retalk(text, talker) if talker else text

    def __str__(self) -> str:
        query = f"?{urlencode(self.options)}" if self.options else ""
        return f"udp://{self.host}:{self.port}{query}"


def parse_target(text: str) -> NmeaTarget:
    """``udp://HOST:PORT[?talkers=PROFILE&FORMATTER=TT...]`` to a target; anything else is
    refused with the rule."""
    parts = urlsplit(text.strip())
    try:
        port = parts.port
    except ValueError:
        port = None
    if parts.scheme != "udp" or not parts.hostname or port is None or not 0 < port < 65536 \
            or parts.path not in ("", "/") or parts.fragment:
        raise ValueError(f"NMEA target must be udp://HOST:PORT (port 1-65535), got {text!r}")
    try:
        options = tuple(parse_qsl(parts.query, keep_blank_values=True, strict_parsing=True))
    except ValueError:
        options = None
    if options is None or len({k for k, _ in options}) != len(options):
        raise ValueError(f"NMEA target {text!r}: the part after ? must be KEY=VALUE pairs "
                         f"joined by &, each key once (talkers={'|'.join(PROFILES)}, or a "
                         f"sentence such as HDT=HE)")
    try:
        return NmeaTarget(parts.hostname, port, options)
    except ValueError as exc:
        raise ValueError(f"NMEA target {text!r}: {exc}") from None


@dataclass
class UdpSender:
    """One non-blocking UDP socket per target; ``send(text)`` to all of them."""

    targets: list[NmeaTarget]
    sent: int = 0
    dropped: int = 0
    errors: int = 0
    last_error: str = ""
    failures: dict = field(default_factory=dict)
    """Per target that failed: its latest error (the report's ``failures``)."""
    _socks: list = field(default_factory=list, repr=False)

    def __post_init__(self):
        for t in self.targets:
            try:                        # resolve once: a name lookup per send could block
                addr = (socket.gethostbyname(t.host) if t.host != "<broadcast>" else t.host, t.port)
            except OSError as exc:
                addr = None
                self._failed(t, f"cannot resolve the host ({exc})")
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.setblocking(False)
            if t.broadcast:
                s.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
            elif addr is not None:
                try:
                    s.connect(addr)             # a datagram connect sends nothing
                except OSError as exc:
                    self._failed(t, exc.strerror or str(exc))
            self._socks.append((s, t, addr))

    def send(self, text: str) -> None:
        """Send ``text`` to every target, each with its own talker for the sentence."""
        for s, t, addr in self._socks:
            if addr is None:
                self.errors += 1
                continue
            data = t.as_sent_to(text).encode("ascii")
            try:
                if t.broadcast:
                    s.sendto(data, addr)
                else:
                    s.send(data)
                self.sent += 1
            except BlockingIOError:
                self.dropped += 1
            except OSError as exc:       # unreachable, refused (ICMP), unknown host
                self.errors += 1
                self._failed(t, f"{errno.errorcode.get(exc.errno, '')} {exc.strerror or exc}")

    def _failed(self, target: NmeaTarget, message: str) -> None:
        self.last_error = f"{target}: {message}"
        self.failures[str(target)] = message

    def close(self) -> None:
        for s, _, _ in self._socks:
            s.close()
        self._socks = []

    def report(self) -> dict:
        return {"targets": [str(t) for t in self.targets], "sent": self.sent,
                "dropped": self.dropped, "errors": self.errors, "last_error": self.last_error,
                "failures": dict(self.failures)}
