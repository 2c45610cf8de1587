"""The helm station under SDL_VIDEODRIVER=dummy: scripted keys, mouse and joystick drive
short trials end to end; the logs are checked."""
import os

os.environ["SDL_VIDEODRIVER"] = "dummy"
os.environ["SDL_AUDIODRIVER"] = "dummy"

import numpy as np  # noqa: E402
import pygame  # noqa: E402
import pytest  # noqa: E402
from helpers import run_cli, write_protocol  # noqa: E402

from shiphandling.experiments.catalogue import Catalogue  # noqa: E402
from shiphandling.experiments.protocol import load_protocol  # noqa: E402
from shiphandling.experiments.trial_log import read_trial  # noqa: E402
from shiphandling.ui.clock import FixedStepClock, FrameClock  # noqa: E402
from shiphandling.ui.input.calibration import Calibration, load_calibration, save_calibration  # noqa: E402
from shiphandling.ui.station import Station, layout  # noqa: E402

TRIALS = ('[[block.trial]]\nname = "one"\nship = "A10-10"\nsea = "heavy"\nduration_s = 20.0\n'
          'run_in_s = 2.0\ndevice = "{device}"\n'
          '[[block.trial]]\nname = "two"\nship = "A10-4"\nsea = "heavy"\nduration_s = 20.0\n'
          'run_in_s = 2.0\ndevice = "{device}"\n')


def key(k, down=True, unicode=""):
    return pygame.event.Event(pygame.KEYDOWN if down else pygame.KEYUP, key=k, mod=0,
                              unicode=unicode)


def station(tmp_path, script, device="keyboard", participant="P001", **kw):
    study = load_protocol(write_protocol(tmp_path / "p.toml", TRIALS.format(device=device)))
    return Station(study, tmp_path / "study", participant=participant, size=(800, 600),
                   clock=FrameClock(), script=script, fps=None, **kw)


def at(schedule):
    """A script posting events at given frames."""
    def script(frame, st):
        for ev in schedule.get(frame, []):
            pygame.event.post(ev)
    return script


def test_fixed_step_clock_never_drifts_more_than_one_step():
    rng = np.random.default_rng(0)
    c = FixedStepClock(0.05, target_fps=60)
    for _ in range(5000):
        c.advance(float(rng.uniform(0.001, 0.08)))
        assert abs(c.steps * 0.05 - c.wall) <= 0.05 + 1e-9
    assert c.late_frames > 0 and c.max_drift <= 0.05 + 1e-9
    c.pause()
    assert c.advance(1.0) == 0


START = {70: [key(pygame.K_SPACE)], 140: [key(pygame.K_SPACE)]}
"""60 frames/s: instructions -> SPACE after the 1 s input guard -> ready -> SPACE; the
countdown takes 3 s, so the first trial runs from about frame 320."""


def test_keyboard_session_end_to_end_with_pause_and_abort(tmp_path):
    sched = {**START, 400: [key(pygame.K_RIGHT)], 460: [key(pygame.K_RIGHT, down=False)],
             600: [key(pygame.K_p)], 660: [key(pygame.K_p)],
             1700: [key(pygame.K_SPACE)],                        # ready for trial two
             2100: [key(pygame.K_ESCAPE)], 2101: [key(pygame.K_y)],
             2300: [key(pygame.K_SPACE)]}
    st = station(tmp_path, at(sched))
    results = st.run(max_frames=2400)
    assert [r["status"] for r in results] == ["complete", "aborted"]
    one = read_trial(tmp_path / "study" / "P001" / "01-main-one")
    f = one.frame
    assert one.status == "complete" and len(f) == 400            # 20 s at dt 0.05
    # helm followed the key: 10 deg/s for 1 s
    assert f.helm_cmd_deg.max() == pytest.approx(10.0, abs=0.2)
    events = "|".join(e for e in f.event if e).split("|")
    assert events == ["pause", "resume"]                 # no step while paused: same row
    pause = one.meta["pauses"][0]                        # pause length from wall times
    assert pause["duration_s"] == pytest.approx(1.0, abs=0.05) and pause["reason"] == "pause"
    assert one.meta["pause_total_s"] == pytest.approx(1.0, abs=0.05)
    walls = [e["wall_s"] for e in one.meta["events"]]
    assert walls[1] - walls[0] == pytest.approx(1.0, abs=0.05)
    # the pause stopped simulated time: 460 - 400 frames of pause are not in the log
    assert one.meta["realtime"]["max_drift_s"] <= 0.05 + 1e-9
    assert one.meta["helm"]["device"] == "keyboard"
    two = read_trial(tmp_path / "study" / "P001" / "02-main-two")
    assert two.status == "aborted" and 0 < len(two.frame) < 400
    assert [e["event"] for e in two.meta["events"]][-2:] == ["pause", "abort"]
    with Catalogue(tmp_path / "study") as cat:
        assert list(cat.frame().status) == ["complete", "aborted"]
    r = run_cli("replay", two.folder, "--check")
    assert r.returncode == 0, r.stdout + r.stderr


class FakeJoystick:
    def __init__(self, values):
        self.values, self.k = values, 0

    def get_axis(self, i):
        v = self.values[min(self.k, len(self.values) - 1)]
        self.k += 1
        return v

    def get_name(self):
        return "fake wheel"

    def get_numaxes(self):
        return 1

    def get_instance_id(self):
        return 0


def test_joystick_trial_and_unplug_mid_trial(tmp_path, monkeypatch):
    joy = FakeJoystick(list(np.linspace(0, 0.5, 20)) + [0.5] * 10000)
    monkeypatch.setattr(Station, "open_joystick", lambda self, index: joy)
    sched = {**START,
             600: [pygame.event.Event(pygame.JOYDEVICEREMOVED, instance_id=0)],
             700: [key(pygame.K_SPACE)],            # device still missing: stays paused
             760: [key(pygame.K_k)],                # continue with the keyboard
             3000: [key(pygame.K_ESCAPE)], 3001: [key(pygame.K_y)]}
    st = station(tmp_path, at(sched), device="joystick")
    st.run(max_frames=1400)
    log = read_trial(tmp_path / "study" / "P001" / "01-main-one")
    f = log.frame
    assert log.meta["helm"]["device"] == "joystick"
    assert f.helm_cmd_deg.max() == pytest.approx(0.5 * 35.0, rel=0.05)   # axis 0.5 of full helm
    ev = "|".join(e for e in f.event if e).split("|")
    assert ev[:4] == ["device_lost", "pause", "keyboard_fallback", "resume"], ev
    assert np.isfinite(f.device_raw).any()


def start_directly(st):
    """Instructions -> ready -> countdown -> running, driving handle/update by hand."""
    for _ in range(2):
        st.clock.t += 1.5                  # past the input guard
        st.tick()
        st.handle(key(pygame.K_SPACE))
    st.clock.t += 3.1
    st.tick()
    st.wait_io()
    st.update(3.1)


def test_mouse_drag_turns_the_wheel(tmp_path):
    st = station(tmp_path, None)
    start_directly(st)
    wheel = layout(st.screen.get_size())["wheel"]
    c = wheel.center
    r = min(wheel.w, wheel.h) * 0.3
    st.handle(pygame.event.Event(pygame.MOUSEBUTTONDOWN, button=1, pos=(c[0], c[1] - r)))
    st.handle(pygame.event.Event(pygame.MOUSEMOTION, pos=(c[0] + r, c[1]), buttons=(1, 0, 0), rel=(0, 0)))
    st.handle(pygame.event.Event(pygame.MOUSEBUTTONUP, button=1, pos=(c[0] + r, c[1])))
    assert st.helm.helm_deg == pytest.approx(90 * 35 / 270, rel=0.02)   # a quarter turn
    assert st.helm.device == "mouse"


def test_participant_entry_and_quit(tmp_path):
    sched = {1: [key(ord(c), unicode=c) for c in "p42"] + [key(pygame.K_RETURN)],
             70: [key(pygame.K_ESCAPE)], 71: [key(pygame.K_y)], 140: [key(pygame.K_SPACE)]}
    st = station(tmp_path, at(sched), participant=None)
    st.run(max_frames=200)
    assert st.participant == "p42" and not st.running and st.results == []


def test_calibration_round_trip_and_dead_zone(tmp_path):
    cal = Calibration(center=0.1, left=-0.8, right=0.9, dead_zone=0.05)
    assert cal.normalise(0.1) == 0.0 and cal.normalise(0.9) == 1.0 and cal.normalise(-0.8) == -1.0
    assert cal.normalise(0.12) == 0.0                        # inside the dead zone
    path = save_calibration("wheel A", cal, tmp_path / "j.json")
    assert load_calibration("wheel A", path) == cal
    assert load_calibration("other", path) == Calibration()


def test_layout_fits_window_at_both_sizes():
    for size in ((1024, 768), (1920, 1080), (800, 600)):
        r = layout(size)
        screen = pygame.Rect(0, 0, *size)
        assert all(screen.contains(v) for v in r.values())
        assert not r["compass"].colliderect(r["wheel"])


def test_screenshots_command(tmp_path):
    p = run_cli("trial", "--screenshots", tmp_path)
    assert p.returncode == 0, p.stderr
    for size in ("1024x768", "1920x1080"):
        shots = sorted(p.stem for p in (tmp_path / size).glob("*.png"))
        assert len(shots) == 19, shots         # no course change in the default protocol
        assert {"13-questionnaire-tlx", "15-questionnaire-handling", "02-form-age"} <= set(shots)
        img = pygame.image.load(str(tmp_path / size / "07-trial.png"))
        assert img.get_size() == tuple(int(v) for v in size.split("x"))


def test_trial_without_display_is_a_clear_error():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    import subprocess
    import sys

    from helpers import ROOT
    p = subprocess.run([sys.executable, "main.py", "trial"], cwd=ROOT, capture_output=True,
                       text=True, env=env, timeout=60)
    assert p.returncode == 2 and "no display" in p.stderr and "Traceback" not in p.stderr


def test_calibration_screen_measures_rest_and_dead_zone(tmp_path, monkeypatch):
    from shiphandling.ui.input.calibration import REST_S, calibrate

    pygame.display.init()
    pygame.font.init()
    pygame.display.set_mode((640, 480))
    rng = np.random.default_rng(1)
    phase = {"value": 0.05}

    class Wheel(FakeJoystick):
        def get_axis(self, i):
            return phase["value"] + (float(rng.normal(0, 0.004)) if phase["value"] == 0.05 else 0)

    joy = Wheel([])
    clock = FrameClock(30)
    script = iter([[key(pygame.K_SPACE)]] + [[]] * int(REST_S * 30 + 5)
                  + [["left"], [key(pygame.K_SPACE)], ["right"], [key(pygame.K_SPACE)]])

    def events():
        evs = next(script, [])
        for e in evs:
            if e == "left":
                phase["value"] = -0.9
            elif e == "right":
                phase["value"] = 0.8
        return [e for e in evs if not isinstance(e, str)]

    monkeypatch.setattr(pygame.event, "get", events)
    cal = calibrate(joy, tmp_path / "j.json", clock=clock)
    assert cal.center == pytest.approx(0.05, abs=0.003) and (cal.left, cal.right) == (-0.9, 0.8)
    assert not cal.invert
    # 3 x the resting noise (about 3 sigma of 0.004) over the half travel 0.85: not the default
    assert 0.02 < cal.dead_zone < 0.1 and cal.dead_zone != Calibration().dead_zone
    assert load_calibration("fake wheel", tmp_path / "j.json") == cal
    assert cal.normalise(0.8) == 1.0 and cal.normalise(-0.9) == -1.0


def test_an_inverted_axis_is_not_accepted_silently(tmp_path, monkeypatch):
    """Turning left raised the raw value: the old calibration stored it and the helm
    ran the wrong way (bang-bang); now the screen asks, and I stores an inverted axis."""
    from shiphandling.ui.input.calibration import CalibrationError, calibrate, calibration_from

    with pytest.raises(CalibrationError, match="not between"):
        calibration_from([0.0] * 10, 0.5, 0.9)
    with pytest.raises(CalibrationError, match="barely apart"):
        calibration_from([0.0] * 10, -0.05, 0.05)
    pygame.display.init()
    pygame.font.init()
    pygame.display.set_mode((640, 480))
    phase = {"value": 0.0}

    class Reversed(FakeJoystick):
        def get_axis(self, i):
            return phase["value"]

    seen = []

    def events():
        seen.append(1)
        n = len(seen)
        if n == 1:
            return [key(pygame.K_SPACE)]
        if n == 80:
            phase["value"] = 0.9                       # "full left" reads high
            return [key(pygame.K_SPACE)]
        if n == 81:
            phase["value"] = -0.9
            return [key(pygame.K_SPACE)]
        if n == 90:
            return [key(pygame.K_i)]
        return []

    monkeypatch.setattr(pygame.event, "get", events)
    cal = calibrate(Reversed([]), tmp_path / "j.json", clock=FrameClock(30))
    assert cal.invert and len(seen) == 90               # it waited for the answer
    assert cal.normalise(0.9) == -1.0 and cal.normalise(-0.9) == 1.0      # left is port
    monkeypatch.setattr(pygame.event, "get", lambda: [pygame.event.Event(pygame.QUIT)])
    assert calibrate(Reversed([]), tmp_path / "j.json") == cal        # QUIT keeps it
