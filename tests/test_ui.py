"""The helm station under SDL_VIDEODRIVER=dummy: scripted keys, mouse and joystick drive
short trials end to end; the logs are checked."""
import os

os.environ["SDL_VIDEODRIVER"] = "dummy"
os.environ["SDL_AUDIODRIVER"] = "dummy"

import numpy as np  # noqa: E402
import pygame  # noqa: E402
import pytest  # noqa: E402
from helpers import run_cli, write_protocol  # noqa: E402

from experiments.catalogue import Catalogue  # noqa: E402
from experiments.protocol import load_protocol  # noqa: E402
from experiments.trial_log import read_trial  # noqa: E402
from ui.clock import FixedStepClock, FrameClock  # noqa: E402
from ui.input.calibration import Calibration, load_calibration, save_calibration  # noqa: E402
from ui.station import Station, layout  # noqa: E402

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


def test_keyboard_session_end_to_end_with_pause_and_abort(tmp_path):
    # frame 60 frames/s: ready -> SPACE; countdown 3 s; then hold RIGHT for 1 s
    sched = {1: [key(pygame.K_SPACE)], 2: [key(pygame.K_SPACE)],
             200: [key(pygame.K_RIGHT)], 260: [key(pygame.K_RIGHT, down=False)],
             400: [key(pygame.K_p)], 460: [key(pygame.K_p)],
             2000: [key(pygame.K_SPACE)],                       # feedback? no: rest/ready
             2001: [key(pygame.K_SPACE)], 2002: [key(pygame.K_SPACE)],
             2400: [key(pygame.K_ESCAPE)], 2401: [key(pygame.K_y)],
             2500: [key(pygame.K_SPACE)]}
    st = station(tmp_path, at(sched))
    results = st.run(max_frames=2600)
    assert [r["status"] for r in results] == ["complete", "aborted"]
    one = read_trial(tmp_path / "study" / "P001" / "01-main-one")
    f = one.frame
    assert one.status == "complete" and len(f) == 400            # 20 s at dt 0.05
    # helm followed the key: 10 deg/s for 1 s, starting ~1.4 s into the trial
    assert f.helm_cmd_deg.max() == pytest.approx(10.0, abs=0.2)
    events = "|".join(e for e in f.event if e).split("|")
    assert events == ["pause", "resume"]                 # no step while paused: same row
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
    sched = {1: [key(pygame.K_SPACE)], 2: [key(pygame.K_SPACE)],
             400: [pygame.event.Event(pygame.JOYDEVICEREMOVED, instance_id=0)],
             500: [key(pygame.K_SPACE)],            # device still missing: stays paused
             560: [key(pygame.K_k)],                # continue with the keyboard
             3000: [key(pygame.K_ESCAPE)], 3001: [key(pygame.K_y)]}
    st = station(tmp_path, at(sched), device="joystick")
    st.run(max_frames=1200)
    log = read_trial(tmp_path / "study" / "P001" / "01-main-one")
    f = log.frame
    assert log.meta["helm"]["device"] == "joystick"
    assert f.helm_cmd_deg.max() == pytest.approx(0.5 * 35.0, rel=0.05)   # axis 0.5 of full helm
    ev = "|".join(e for e in f.event if e).split("|")
    assert ev[:3] == ["device_lost", "keyboard_fallback", "resume"], ev
    assert np.isfinite(f.device_raw).any()


def test_mouse_drag_turns_the_wheel(tmp_path):
    st = station(tmp_path, None)
    st.handle(key(pygame.K_SPACE))
    st.handle(key(pygame.K_SPACE))
    st.update(3.1)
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
             3: [key(pygame.K_ESCAPE)], 4: [key(pygame.K_y)], 6: [key(pygame.K_SPACE)]}
    st = station(tmp_path, at(sched), participant=None)
    st.run(max_frames=50)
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
        shots = sorted((tmp_path / size).glob("*.png"))
        assert len(shots) == 11
        img = pygame.image.load(str(tmp_path / size / "05-trial.png"))
        assert img.get_size() == tuple(int(v) for v in size.split("x"))


def test_trial_without_display_is_a_clear_error():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    import subprocess
    import sys

    from helpers import ROOT
    p = subprocess.run([sys.executable, "main.py", "trial"], cwd=ROOT, capture_output=True,
                       text=True, env=env, timeout=60)
    assert p.returncode == 2 and "no display" in p.stderr and "Traceback" not in p.stderr


def test_calibration_screen_records_centre_left_right(tmp_path, monkeypatch):
    from ui.input.calibration import calibrate

    pygame.display.init()
    pygame.font.init()
    pygame.display.set_mode((640, 480))
    # each loop of the screen reads the axis once on SPACE and once to display it
    joy = FakeJoystick([0.05, 0.05, -0.9, -0.9, 0.8])
    monkeypatch.setattr(pygame.event, "get", lambda: [key(pygame.K_SPACE)])
    cal = calibrate(joy, tmp_path / "j.json")
    assert (cal.center, cal.left, cal.right) == (0.05, -0.9, 0.8)
    assert load_calibration("fake wheel", tmp_path / "j.json") == cal
    assert cal.normalise(0.8) == 1.0 and cal.normalise(-0.9) == -1.0
