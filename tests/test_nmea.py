"""NMEA 0183 output (issue 19): sentences, checksums, limits, and what a receiver on a
loopback socket gets during a trial, checked against the trial's own log."""

from __future__ import annotations

import math
import shutil
import socket
import threading
import time
from datetime import datetime, timezone
from functools import reduce

import numpy as np
import pynmea2
import pytest
from helpers import run_cli, write_protocol

from shiphandling.experiments.adhoc import single_trial_spec
from shiphandling.experiments.trial_run import run_trial
from shiphandling.experiments.nmea import sentences as s
from shiphandling.experiments.nmea import settings_from
from shiphandling.experiments.nmea.geo import plan_to_latlon, radii
from shiphandling.experiments.nmea.output import parse_target
from shiphandling.experiments.protocol import ProtocolError, load_protocol
from shiphandling.experiments.trial_log import read_trial

EPOCH = datetime(2026, 12, 14, 10, 0, 0, tzinfo=timezone.utc)


def _checked(line: str) -> list[str]:
    """Fields of a sentence after verifying its frame and checksum by hand."""
    assert line.startswith("$") and "*" in line
    body, cs = line[1:].split("*")
    assert int(cs, 16) == reduce(lambda a, c: a ^ ord(c), body, 0)
    return body.split(",")


ALL = [s.hdt("HE", 359.97), s.rot("TI", -725.4), s.rsa("II", -35.0),
       s.htd("AG", commanded_rudder_deg=-35.0, course_deg=359.99, heading_deg=359.99,
             rudder_limit_deg=35.0, off_heading_limit_deg=10.0, rudder_at_limit=True,
             off_heading=True),
       s.gga("GP", EPOCH, 86399.99, -84.99999, -179.99999),
       s.rmc("GP", EPOCH, 12.3, 84.9, 179.9, 99.0, 359.99), s.gll("GP", EPOCH, 1.0, 0.0, 0.0),
       s.vhw("VW", 359.99, 40.0), s.mwv("WI", 359.99, 99.9), s.trd("II", 12, 100.0, 359.99)]


@pytest.mark.parametrize("line", ALL, ids=[x[3:6] for x in ALL])
def test_every_sentence_is_framed_checksummed_and_short_enough(line):
    assert line.endswith("\r\n") and len(line) <= s.MAX_CHARS
    fields = _checked(line.strip())
    assert len(fields[0]) == 5 and fields[0][:2].isupper()
    if fields[0][2:] not in ("HTD", "TRD"):            # pynmea2 knows the others
        pynmea2.parse(line.strip(), check=True)


def test_fields_read_back_with_pynmea2():
    assert float(pynmea2.parse(s.hdt("HE", 359.97).strip()).heading) == 0.0   # wraps
    r = pynmea2.parse(s.rot("TI", -12.34).strip())
    assert float(r.rate_of_turn) == -12.3 and r.status == "A"
    g = pynmea2.parse(s.gga("GP", EPOCH, 12.34, 34.2, -132.4).strip())
    assert g.latitude == pytest.approx(34.2, abs=1e-7) and g.longitude == pytest.approx(-132.4, abs=1e-7)
    assert g.timestamp.strftime("%H%M%S.%f") == "100012.340000"
    m = pynmea2.parse(s.rmc("GP", EPOCH, 3600.0, 0.5, 0.5, 1852 / 3600, 90).strip())
    assert float(m.spd_over_grnd) == 1.0 and m.datestamp.isoformat() == "2026-12-14"
    htd = _checked(s.htd("AG", commanded_rudder_deg=-7.46, course_deg=5.0, heading_deg=3.2,
                         rudder_limit_deg=35, off_heading_limit_deg=10, rudder_at_limit=False,
                         off_heading=False).strip())
    assert htd[2:4] == ["7.5", "L"] and htd[10] == "5.0" and htd[17] == "3.2"


def test_too_long_or_bad_talker_is_refused():
    with pytest.raises(s.SentenceError, match="over 82"):
        s.sentence("II", "TXT", ["x" * 80])
    with pytest.raises(s.SentenceError, match="talker"):
        s.hdt("hE", 1.0)


def test_plan_metres_to_latitude_and_longitude():
    """1 minute of latitude is 1852 m only near 45 deg; the WGS-84 radii say how many
    metres a degree is at the reference, and east metres shrink with cos(lat)."""
    M, N = radii(0.0)
    assert M == pytest.approx(6335439.327, abs=1e-3) and N == pytest.approx(6378137.0)
    lat, lon = plan_to_latlon(1000.0, 0.0, 60.0, 10.0)
    assert (lat - 60.0) * math.pi / 180 * radii(60.0)[0] == pytest.approx(1000.0)
    lat, lon = plan_to_latlon(0.0, 1000.0, 60.0, 10.0)
    assert (lon - 10.0) * math.pi / 180 * radii(60.0)[1] * 0.5 == pytest.approx(1000.0)


@pytest.mark.parametrize("text", ["tcp://1.2.3.4:10", "udp://host", "udp://host:0",
                                  "udp://:10110", "10110", "udp://h:99999"])
def test_bad_targets_are_refused(text):
    with pytest.raises(ValueError, match="udp://HOST:PORT"):
        parse_target(text)


class Receiver:
    """A loopback UDP socket drained by a thread (the kernel buffer alone is small)."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.lines: list[str] = []
        self._stop = False
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self):
        while not self._stop:
            try:
                self.lines.append(self.sock.recv(4096).decode("ascii"))
            except socket.timeout:
                continue

    def stop(self) -> list[str]:
        time.sleep(0.3)
        self._stop = True
        self.thread.join()
        self.sock.close()
        return self.lines

    def by_type(self, kind: str) -> list[str]:
        return [x.strip() for x in self.lines if x[3:6] == kind]


def test_a_course_trial_sends_what_its_log_holds(tmp_path):
    rx = Receiver()
    spec = single_trial_spec("A10-10", "heavy", 30.0, seed=3, participant="nmea-1")
    nmea = settings_from([f"udp://127.0.0.1:{rx.port}"])
    r = run_trial(spec, tmp_path, nmea=nmea, speed=20.0)
    rx.stop()
    assert r["status"] == "complete" and r["nmea"]["sent"] > 0 and r["nmea"]["errors"] == 0
    f = read_trial(r["path"]).frame
    heading_rows = f[np.isclose((f.t_s * 10) % 1, 0) | np.isclose((f.t_s * 10) % 1, 1)]
    hdt, rot, rsa, htd = (rx.by_type(k) for k in ("HDT", "ROT", "RSA", "HTD"))
    assert len(hdt) == len(rot) == len(rsa) == len(htd) == len(heading_rows) == 300   # 10 Hz
    for line, row in zip(hdt, heading_rows.itertuples()):
        got = float(pynmea2.parse(line, check=True).heading)
        assert abs((got - row.heading_deg + 180) % 360 - 180) <= 0.05 + 1e-9
    for line, row in zip(rot, heading_rows.itertuples()):
        assert float(pynmea2.parse(line, check=True).rate_of_turn) == \
            pytest.approx(row.yaw_rate_degps * 60, abs=0.05 + 1e-9)
    for line, row in zip(rsa, heading_rows.itertuples()):
        assert float(pynmea2.parse(line, check=True).rsa_starboard) == \
            pytest.approx(row.rudder_deg, abs=0.05 + 1e-9)
    for line, row in zip(htd, heading_rows.itertuples()):
        fields = _checked(line)
        cmd = float(fields[2]) * (-1 if fields[3] == "L" else 1)
        assert cmd == pytest.approx(np.clip(row.helm_cmd_deg, -35, 35), abs=0.05 + 1e-9)
        assert float(fields[10]) == pytest.approx(row.course_deg % 360, abs=0.05 + 1e-9)
    gga = [pynmea2.parse(x, check=True) for x in rx.by_type("GGA")]
    assert len(gga) == 30                                                       # 1 Hz
    times = [g.timestamp.hour * 3600 + g.timestamp.minute * 60 + g.timestamp.second
             + g.timestamp.microsecond / 1e6 for g in gga]
    assert np.allclose(np.diff(times) % 86400, 1.0)          # the simulation clock


def test_a_dp_trial_sends_its_logged_position(tmp_path):
    proto = write_protocol(tmp_path / "p.toml", '[[block.trial]]\nname = "dp"\nkind = "dp"\n'
                           'allocator = "explicit"\nweather = "moderate"\nduration_s = 20.0\n'
                           'run_in_s = 5.0\nstart_offset = [30.0, -20.0, 2.0]\n')
    spec = load_protocol(proto).trials_for("nmea-dp")[0]
    rx = Receiver()
    r = run_trial(spec, tmp_path / "s", nmea=settings_from([f"udp://127.0.0.1:{rx.port}"],
                                                           origin=(60.0, 5.0)), speed=20.0)
    rx.stop()
    f = read_trial(r["path"]).frame
    gga = [pynmea2.parse(x, check=True) for x in rx.by_type("GGA")]
    rows = f[np.isclose(f.t_s % 1.0, 0) | np.isclose(f.t_s % 1.0, 1)]
    assert len(gga) == len(rows) == 20
    M, N = radii(60.0)
    for g, row in zip(gga, rows.itertuples()):
        north = math.radians(g.latitude - 60.0) * M
        east = math.radians(g.longitude - 5.0) * N * math.cos(math.radians(60.0))
        # 5 decimals of a minute: 1.9 cm north, 0.9 cm east at 60 deg
        assert north == pytest.approx(row.north_m, abs=0.02)
        assert east == pytest.approx(row.east_m, abs=0.02)
    assert len(rx.by_type("TRD")) == 3 * 20 and len(rx.by_type("MWV")) == 20
    for line in rx.by_type("VHW") + rx.by_type("MWV") + rx.by_type("RMC") + rx.by_type("GLL"):
        pynmea2.parse(line, check=True)


def test_unreachable_targets_never_fail_the_trial(tmp_path):
    closed = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    closed.bind(("127.0.0.1", 0))
    port = closed.getsockname()[1]
    closed.close()                                            # nobody listens there
    spec = single_trial_spec("A10-10", "heavy", 10.0, participant="nmea-2")
    nmea = settings_from([f"udp://127.0.0.1:{port}", "udp://no-such-host.invalid:10110"])
    t0 = time.monotonic()
    r = run_trial(spec, tmp_path, nmea=nmea)
    assert time.monotonic() - t0 < 10
    assert r["status"] == "complete" and r["nmea"]["errors"] > 0
    failures = r["nmea"]["failures"]
    assert "cannot resolve" in failures["udp://no-such-host.invalid:10110"]
    assert "ECONNREFUSED" in failures[f"udp://127.0.0.1:{port}"]      # counted, not "0 failed"
    # the same trial without NMEA writes the same log
    plain = run_trial(single_trial_spec("A10-10", "heavy", 10.0, participant="nmea-2"),
                      tmp_path / "plain")
    assert read_trial(plain["path"]).frame.equals(read_trial(r["path"]).frame)


def test_a_closed_port_is_counted_as_failed():
    """An unconnected UDP socket never hears the ICMP "port unreachable": a closed target
    port was reported as 0 failed."""
    from shiphandling.experiments.nmea.output import NmeaTarget, UdpSender

    closed = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    closed.bind(("127.0.0.1", 0))
    port = closed.getsockname()[1]
    closed.close()
    sender = UdpSender([NmeaTarget("127.0.0.1", port)])
    for _ in range(20):
        sender.send("$HEHDT,12.3,T*2C\r\n")
        time.sleep(0.005)
    report = sender.report()
    sender.close()
    assert report["errors"] > 0 and "ECONNREFUSED" in report["last_error"], report
    assert report["sent"] + report["errors"] + report["dropped"] == 20


def test_cli_replay_streams_a_log_and_reports(tmp_path):
    rx = Receiver()
    r = run_cli("simulate", "--ship", "A10-4", "--sea", "heavy", "--duration", "10",
                "--out", str(tmp_path), "--json")
    import json

    path = json.loads(r.stdout)[0]["path"]
    out = run_cli("replay", path, "--nmea", f"udp://127.0.0.1:{rx.port}", "--speed", "50")
    rx.stop()
    assert out.returncode == 0, out.stderr
    assert "sentences sent" in out.stdout and len(rx.by_type("HDT")) == 100
    bad = run_cli("simulate", "--ship", "A10-4", "--sea", "heavy", "--duration", "5",
                  "--out", str(tmp_path), "--nmea", "tcp://x:1")
    assert bad.returncode == 2 and "udp://HOST:PORT" in bad.stderr


@pytest.mark.parametrize("station, message", [
    ('nmea = "udp://a:1"', "list of"),
    ('nmea = ["udp://a"]', "udp://HOST:PORT"),
    ('nmea_heading_hz = 100', "at most 50"),
    ('nmea_origin = [95.0, 0.0]', "nmea_origin"),
])
def test_protocol_station_nmea_keys_are_checked(tmp_path, station, message):
    p = write_protocol(tmp_path / "p.toml", '[[block.trial]]\nname = "t"\nship = "A10-4"\n',
                       extra=f"[station]\n{station}\n")
    with pytest.raises(ProtocolError, match=message):
        load_protocol(p)


def test_protocol_station_nmea_settings(tmp_path):
    p = write_protocol(tmp_path / "p.toml", '[[block.trial]]\nname = "t"\nship = "A10-4"\n',
                       extra='[station]\nnmea = ["udp://127.0.0.1:10110"]\nnmea_position_hz = 2\n'
                             'nmea_origin = [35.0, 139.7]\n')
    settings = load_protocol(p).station.nmea_settings()
    assert settings.position_hz == 2.0 and settings.origin == (35.0, 139.7)
    assert [str(t) for t in settings.targets] == ["udp://127.0.0.1:10110"]


# --- talkers gpsd and bridge software accept (issue 34 item 4) ---------------------------

GPSD_322_DROPS = {"HE", "AG", "VW"}
"""Talkers gpsd 3.22's packet layer drops, measured with gpsd 3.22 (see talkers.py)."""


def test_a_target_gets_its_own_talkers_and_the_default_is_gpsd_safe():
    """Two targets of one trial: the default one receives no talker gpsd 3.22 drops (it
    had HEHDT, AGHTD, VWVHW); ``?talkers=devices&ROT=HC`` gets the per-device talkers with
    one override; the fields and checksums are the same sentence otherwise."""
    from shiphandling.experiments.nmea.output import UdpSender

    rx_default, rx_devices = Receiver(), Receiver()
    plain = parse_target(f"udp://127.0.0.1:{rx_default.port}")
    devices = parse_target(f"udp://127.0.0.1:{rx_devices.port}?talkers=devices&ROT=HC")
    assert str(devices).endswith("?talkers=devices&ROT=HC")
    assert parse_target(str(devices)) == devices                 # the report round-trips
    sender = UdpSender([plain, devices])
    for line in ALL:
        sender.send(line)
    got_default, got_devices = rx_default.stop(), rx_devices.stop()
    sender.close()
    assert len(got_default) == len(got_devices) == len(ALL)
    assert not {x[1:3] for x in got_default} & GPSD_322_DROPS
    by_formatter = {x[3:6]: x for x in got_devices}
    assert by_formatter["HDT"].startswith("$HEHDT") and by_formatter["HTD"].startswith("$AGHTD")
    assert by_formatter["VHW"].startswith("$VWVHW") and by_formatter["ROT"].startswith("$HCROT")
    for a, b in zip(sorted(got_default, key=lambda x: x[3:6]),
                    sorted(got_devices, key=lambda x: x[3:6])):
        _checked(a.strip()), _checked(b.strip())
        assert a.split("*")[0][3:] == b.split("*")[0][3:]          # same fields


@pytest.mark.parametrize("text, message", [
    ("udp://h:1?talkers=gyro", "not a profile"),
    ("udp://h:1?HDX=HE", "neither talkers= nor a sentence"),
    ("udp://h:1?HDT=he", "two upper-case letters"),
    ("udp://h:1?HDT=HE&HDT=II", "each key once"),
    ("udp://h:1?HDT", "KEY=VALUE"),
])
def test_bad_talker_options_are_refused_with_the_rule(text, message):
    with pytest.raises(ValueError, match=message):
        parse_target(text)


def test_a_bad_talker_option_on_the_command_line_is_one_line(tmp_path):
    r = run_cli("simulate", "--ship", "A10-4", "--sea", "heavy", "--duration", "5",
                "--out", str(tmp_path),
                "--nmea", "udp://127.0.0.1:10110?talkers=gyro")
    assert r.returncode == 2 and "not a profile" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.skipif(shutil.which("gpsd") is None or shutil.which("gpspipe") is None,
                    reason="gpsd is not installed (apt-get install gpsd gpsd-clients)")
def test_gpsd_reads_the_default_talkers(tmp_path):
    """A real gpsd reading our UDP output: with the default talkers it reports the heading
    (ATT) and the position (TPV) of the trial; with per-device talkers HDT is dropped."""
    import json
    import subprocess

    def free_port(kind):
        with socket.socket(socket.AF_INET, kind) as probe:
            probe.bind(("127.0.0.1", 0))
            return probe.getsockname()[1]

    def gpsd_sees(options: str) -> list[dict]:
        udp, ctl = free_port(socket.SOCK_DGRAM), free_port(socket.SOCK_STREAM)
        daemon = subprocess.Popen(["gpsd", "-N", "-n", "-S", str(ctl),
                                   f"udp://127.0.0.1:{udp}"], stderr=subprocess.DEVNULL)
        try:
            deadline = time.monotonic() + 20
            while True:                  # poll for the control port, never a fixed sleep
                try:
                    socket.create_connection(("127.0.0.1", ctl), timeout=0.5).close()
                    break
                except OSError:
                    assert time.monotonic() < deadline, "gpsd did not start"
                    time.sleep(0.1)
            pipe = subprocess.Popen(["gpspipe", "-w", f"127.0.0.1:{ctl}"],
                                    stdout=subprocess.PIPE, text=True)
            time.sleep(0.5)
            spec = single_trial_spec("A10-10", "heavy", 10.0, seed=1, participant="gpsd-1")
            nmea = settings_from([f"udp://127.0.0.1:{udp}{options}"])
            run_trial(spec, tmp_path / (options.strip("?") or "default"), nmea=nmea, speed=5.0)
            time.sleep(1.0)
            pipe.terminate()
            out = pipe.communicate(timeout=10)[0]
        finally:
            daemon.terminate()
            daemon.wait(timeout=10)
        return [json.loads(x) for x in out.splitlines() if x.startswith("{")]

    seen = gpsd_sees("")
    headings = [m["heading"] for m in seen if m.get("class") == "ATT" and "heading" in m]
    fixes = [m for m in seen if m.get("class") == "TPV" and "lat" in m]
    assert len(headings) >= 20 and fixes, seen[:5]
    assert all(0.0 <= h < 360.0 for h in headings)
    devices = gpsd_sees("?talkers=devices")
    assert not [m for m in devices if m.get("class") == "ATT" and "heading" in m]
