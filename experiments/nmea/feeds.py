"""From log rows to NMEA sentences: what each kind of trial sends, and when.

A feed is handed every row a session logs (or a recorded log's rows, for replay) and
sends, on the simulation clock, the heading group at ``heading_hz`` and the position
group at ``position_hz`` (group k is due at the first row with t >= k / rate). Sentence
times are ``epoch`` + t (the wall-clock UTC when the trial started, unless given).

Course keeping (the log has no position: the Nomoto model steers heading only):
heading group HDT (heading_deg), ROT (yaw_rate_degps x 60, the indicator's rate),
RSA (rudder_deg), HTD (commanded rudder helm_cmd_deg, heading to steer course_deg);
position group GGA, RMC, VHW dead-reckoned at the ship's speed V along the heading from
the reference point (not in the log; for chart plotters to draw the ship moving).

DP: heading group HDT, ROT (r_degps x 60); position group GGA, RMC, GLL (north_m,
east_m around the reference point), VHW (speed through water: body surge minus the
current), MWV (relative wind: mean wind + gust_mps against the vessel's velocity), TRD
per thruster (thr{i}_azimuth_deg; RPM as % of maximum from thrust ~ RPM^2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from datetime import datetime, timezone

from . import sentences as s
from .geo import check_origin, plan_to_latlon
from .output import NmeaTarget, UdpSender
from .talkers import DEFAULT_PROFILE, PROFILES

TALK = PROFILES[DEFAULT_PROFILE]
"""The talkers sentences are built with; each target re-talks them (``talkers.py``)."""

__all__ = ["NmeaSettings", "Feed", "CourseFeed", "DPFeed", "DEFAULT_ORIGIN"]

DEFAULT_ORIGIN = (34.20, 132.40)
"""Reference point (deg N, deg E): Hiroshima Bay, after the thesis's simulator."""
OFF_HEADING_LIMIT_DEG = 10.0


@dataclass(frozen=True)
class NmeaSettings:
    """Where and how often to send. Rates in Hz on the simulation clock."""

    targets: tuple[NmeaTarget, ...]
    heading_hz: float = 10.0
    position_hz: float = 1.0
    origin: tuple[float, float] = DEFAULT_ORIGIN
    epoch: datetime | None = None

    def __post_init__(self):
        if not self.targets:
            raise ValueError("NMEA output needs at least one udp://HOST:PORT target")
        for name in ("heading_hz", "position_hz"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and 0 < v <= 50):
                raise ValueError(f"NMEA {name.replace('_hz', '')} rate must be in (0, 50] Hz, "
                                 f"got {v!r}")
        check_origin(*self.origin)

    def to_dict(self) -> dict:
        return {"targets": [str(t) for t in self.targets], "heading_hz": self.heading_hz,
                "position_hz": self.position_hz, "origin": list(self.origin)}


@dataclass
class Feed:
    """Base: scheduling, the sender, and failure counting (a feed never raises)."""

    columns: tuple[str, ...]
    spec: object
    settings: NmeaSettings
    sender: UdpSender | None = None
    _col: dict = field(default_factory=dict, init=False, repr=False)

    def __post_init__(self):
        self._col = {c: i for i, c in enumerate(self.columns)}
        self.sender = self.sender or UdpSender(list(self.settings.targets))
        self.epoch = self.settings.epoch or datetime.now(timezone.utc).replace(microsecond=0)
        self._next = {"heading": 0, "position": 0}
        self.failures = 0
        self.last_failure = ""

    def value(self, row, name: str) -> float:
        return float(row[self._col[name]])

    def _due(self, group: str, t: float, hz: float) -> bool:
        if t + 1e-9 >= self._next[group] / hz:
            self._next[group] = math.floor((t + 1e-9) * hz) + 1
            return True
        return False

    def __call__(self, row) -> None:
        try:
            t = self.value(row, "t_s")
            self.track(row)
            out = []
            if self._due("heading", t, self.settings.heading_hz):
                out += self.heading_group(row)
            if self._due("position", t, self.settings.position_hz):
                out += self.position_group(row, t)
            for text in out:
                self.sender.send(text)
        except Exception as exc:        # noqa: BLE001 - output must never end a trial
            self.failures += 1
            self.last_failure = f"{type(exc).__name__}: {exc}"

    def track(self, row) -> None:
        """Per-row bookkeeping (dead reckoning); nothing by default."""

    def report(self) -> dict:
        return {**self.sender.report(), "feed_failures": self.failures,
                "last_feed_failure": self.last_failure, **self.settings.to_dict()}

    def close(self) -> None:
        self.sender.close()


class CourseFeed(Feed):
    def __post_init__(self):
        super().__post_init__()
        self.north = self.east = 0.0

    def track(self, row) -> None:
        psi, V, dt = self.value(row, "heading_rad"), self.spec.ship.V, self.spec.dt
        self._here = (self.north, self.east)
        self.north += V * math.cos(psi) * dt
        self.east += V * math.sin(psi) * dt

    def heading_group(self, row) -> list[str]:
        heading, rudder = self.value(row, "heading_deg"), self.value(row, "rudder_deg")
        limit = math.degrees(self.spec.ship.rudder_max)
        cmd = max(-limit, min(limit, self.value(row, "helm_cmd_deg")))
        err = self.value(row, "heading_error_deg")
        return [s.hdt(TALK["HDT"], heading),
                s.rot(TALK["ROT"], self.value(row, "yaw_rate_degps") * 60.0),
                s.rsa(TALK["RSA"], rudder),
                s.htd(TALK["HTD"], commanded_rudder_deg=cmd,
                      course_deg=self.value(row, "course_deg"),
                      heading_deg=heading, rudder_limit_deg=limit,
                      off_heading_limit_deg=OFF_HEADING_LIMIT_DEG,
                      rudder_at_limit=abs(rudder) >= limit - 0.05,
                      off_heading=abs(err) > OFF_HEADING_LIMIT_DEG)]

    def position_group(self, row, t) -> list[str]:
        lat, lon = plan_to_latlon(*self._here, *self.settings.origin)
        heading, V = self.value(row, "heading_deg"), self.spec.ship.V
        return [s.gga(TALK["GGA"], self.epoch, t, lat, lon),
                s.rmc(TALK["RMC"], self.epoch, t, lat, lon, V, heading), s.vhw(TALK["VHW"], heading, V)]


class DPFeed(Feed):
    def heading_group(self, row) -> list[str]:
        return [s.hdt(TALK["HDT"], self.value(row, "heading_deg")),
                s.rot(TALK["ROT"], self.value(row, "r_degps") * 60.0)]

    def position_group(self, row, t) -> list[str]:
        lat, lon = plan_to_latlon(self.value(row, "north_m"), self.value(row, "east_m"),
                                  *self.settings.origin)
        psi = self.value(row, "heading_rad")
        u, v = self.value(row, "u_mps"), self.value(row, "v_mps")
        vn, ve = u * math.cos(psi) - v * math.sin(psi), u * math.sin(psi) + v * math.cos(psi)
        env = self.spec.weather
        c, to = self.value(row, "current_mps"), math.radians(env.current_to_deg)
        surge_water = u - (c * math.cos(to) * math.cos(psi) + c * math.sin(to) * math.sin(psi))
        w, frm = env.wind_mps + self.value(row, "gust_mps"), math.radians(env.wind_from_deg)
        wn, we = -w * math.cos(frm) - vn, -w * math.sin(frm) - ve     # apparent, towards
        rel = math.degrees(math.atan2(-we, -wn)) - math.degrees(psi)  # from, off the bow
        heading = self.value(row, "heading_deg")
        out = [s.gga(TALK["GGA"], self.epoch, t, lat, lon),
               s.rmc(TALK["RMC"], self.epoch, t, lat, lon, math.hypot(vn, ve),
                     math.degrees(math.atan2(ve, vn))),
               s.gll(TALK["GLL"], self.epoch, t, lat, lon), s.vhw(TALK["VHW"], heading, surge_water),
               s.mwv(TALK["MWV"], rel, math.hypot(wn, we))]
        for i, thr in enumerate(self.spec.layout.thrusters, start=1):
            T = abs(self.value(row, f"thr{i}_thrust_N"))
            pct = 100.0 * math.sqrt(T / thr.thrust_max) if math.isfinite(thr.thrust_max) else None
            out.append(s.trd(TALK["TRD"], i, pct, self.value(row, f"thr{i}_azimuth_deg")))
        return out
