"""The DP station under SDL_VIDEODRIVER=dummy: a scripted joystick drives a short DP
trial end to end, a joystick with too few axes falls back to the keyboard, the logs
replay exactly, and the screenshots are drawn."""
import os

os.environ["SDL_VIDEODRIVER"] = "dummy"
os.environ["SDL_AUDIODRIVER"] = "dummy"

import numpy as np  # noqa: E402
import pygame  # noqa: E402
import pytest  # noqa: E402
from helpers import run_cli, write_protocol  # noqa: E402

from shiphandling.experiments.protocol import load_protocol  # noqa: E402
from shiphandling.experiments.trial_log import read_trial  # noqa: E402
from shiphandling.ui.clock import FrameClock  # noqa: E402
from shiphandling.ui.input.dp import DPHumanInput  # noqa: E402
from shiphandling.ui.station import Station  # noqa: E402

TRIAL = ('[[block.trial]]\nname = "hold"\nkind = "dp"\nallocator = "explicit"\nsector_deg = 60.0\n'
         'weather = "moderate"\nduration_s = 20.0\nrun_in_s = 2.0\ndevice = "joystick"\n'
         'start_offset = [3.0, 0.0, 0.0]\n')


class StickJoystick:
    """A joystick whose axes follow a script: axes(k) -> tuple of values at sample k."""

    def __init__(self, n_axes, axes):
        self.n_axes, self.axes, self.k = n_axes, axes, 0

    def get_axis(self, i):
        v = self.axes(self.k // self.n_axes)[i]
        self.k += 1
        return v

    def get_numaxes(self):
        return self.n_axes

    def get_name(self):
        return f"fake {self.n_axes}-axis stick"

    def get_instance_id(self):
        return 0


def key(k, down=True):
    return pygame.event.Event(pygame.KEYDOWN if down else pygame.KEYUP, key=k, mod=0, unicode="")


START = {70: [key(pygame.K_SPACE)], 140: [key(pygame.K_SPACE)]}
"""Past the 1 s input guard of the instructions and ready screens (60 frames/s); the
trial runs from about frame 320."""


def at(schedule):
    def script(frame, st):
        for ev in schedule.get(frame, []):
            pygame.event.post(ev)
    return script


def run_station(tmp_path, joystick, schedule, frames):
    study = load_protocol(write_protocol(tmp_path / "p.toml", TRIAL))
    st = Station(study, tmp_path / "study", participant="P001", size=(800, 600), clock=FrameClock(),
                 script=at(schedule), fps=None)
    st.open_joystick = lambda index: joystick
    results = st.run(max_frames=frames)
    return st, results, read_trial(tmp_path / "study" / "P001" / "01-main-hold")


def test_scripted_joystick_drives_a_dp_trial_end_to_end(tmp_path):
    # stick pushed half forward (SDL: negative), a quarter right, twist a tenth clockwise
    joy = StickJoystick(3, lambda k: (0.25, -0.5, 0.1) if k < 200 else (0.0, 0.0, 0.0))
    sched = {**START, 600: [key(pygame.K_p)], 630: [key(pygame.K_p)]}
    st, results, log = run_station(tmp_path, joy, sched, frames=1900)
    f = log.frame
    assert log.status == "complete" and len(f) == 400
    assert log.meta["helm"]["device"] == "joystick" and log.meta["interface"] == "pygame DP station"
    tau_max = np.array(log.meta["spec"]["vessel"]["tau_max"])
    first = f.iloc[:200]
    # deflections after the 5% dead zone: (0.5 - 0.05) / 0.95 etc., times tau_max
    expect = np.array([(0.5 - 0.05) / 0.95, (0.25 - 0.05) / 0.95, (0.1 - 0.05) / 0.95])
    assert np.allclose(first[["input_x", "input_y", "input_n"]].to_numpy(), expect)
    assert np.allclose(first[["X_cmd_N", "Y_cmd_N", "N_cmd_Nm"]].to_numpy(), expect * tau_max)
    assert (f.iloc[200:][["X_cmd_N", "Y_cmd_N", "N_cmd_Nm"]] == 0).all().all()
    # pushing ahead and to starboard moves the vessel that way relative to its start
    assert f.north_m.iloc[199] > f.north_m.iloc[0] and f.u_mps.iloc[199] > 0
    events = "|".join(e for e in f.event if e).split("|")   # no samples while paused
    assert events == ["pause", "resume"] == [e["event"] for e in log.meta["events"]]
    assert results[0]["status"] == "complete" and np.isfinite(results[0]["rms_position_m"])
    r = run_cli("replay", log.folder, "--check")
    assert r.returncode == 0 and "check passed" in r.stdout, r.stdout + r.stderr


def test_joystick_with_too_few_axes_falls_back_to_the_keyboard(tmp_path):
    joy = StickJoystick(2, lambda k: (0.9, -0.9))
    sched = {**START, 400: [key(pygame.K_w)], 460: [key(pygame.K_w, down=False)],
             500: [key(pygame.K_ESCAPE)], 501: [key(pygame.K_y)]}
    st, results, log = run_station(tmp_path, joy, sched, frames=600)
    helm = log.meta["helm"]
    assert helm["device"] == "keyboard" and helm["requested_device"] == "joystick"
    assert "has 2 axis(es); DP needs 3" in helm["device_note"]
    assert "keyboard_fallback" in log.frame.event.iloc[0]
    assert log.status == "aborted" and log.frame.X_cmd_N.max() > 0   # W pushed ahead
    assert log.frame.Y_cmd_N.abs().max() == 0                        # the stick is ignored
    r = run_cli("replay", log.folder, "--check")                     # aborted logs replay too
    assert r.returncode == 0, r.stdout + r.stderr


def test_keyboard_levers_ramp_hold_and_zero():
    inp = DPHumanInput((3e5, 3e5, 6e6), dt=0.05)
    inp.handle_event(key(pygame.K_w))
    for _ in range(20):                    # 1 s at 0.5 of full command per s
        tau = inp.command()
    inp.handle_event(key(pygame.K_w, down=False))
    assert tau[0] == pytest.approx(0.5 * 3e5) and inp.command()[0] == pytest.approx(0.5 * 3e5)
    inp.handle_event(key(pygame.K_q))
    for _ in range(60):
        tau = inp.command()
    assert tau[2] == pytest.approx(-6e6)   # saturates at full port turn
    inp.handle_event(key(pygame.K_x))
    inp.handle_event(key(pygame.K_q, down=False))
    assert not np.any(inp.command())


def test_dp_screenshots_render_every_screen(tmp_path):
    from shiphandling.ui.screenshots import render_screens

    study = load_protocol(write_protocol(tmp_path / "p.toml", TRIAL))
    paths = render_screens(study, tmp_path / "shots", sizes=((1024, 768),))
    assert len(paths) == 19
    trial = pygame.image.load(str(tmp_path / "shots" / "1024x768" / "07-trial.png"))
    assert trial.get_size() == (1024, 768)
    # the plan view is sea-coloured with a light hull on it; the right panel is drawn
    px = pygame.surfarray.array3d(trial)
    plan = px[:600, :700]
    assert (np.abs(plan - np.array([22, 48, 72])).sum(axis=2) < 10).mean() > 0.5
    assert (plan.min(axis=2) > 180).mean() > 0.02


def test_dp_axes_option_maps_a_gamepad_right_stick(tmp_path):
    """--dp-axes 1,0,3: yaw from axis 3; a 4-axis pad then has enough axes."""
    joy = StickJoystick(4, lambda k: (0.0, 0.0, 0.0, -0.6))
    study = load_protocol(write_protocol(tmp_path / "p.toml", TRIAL))
    st = Station(study, tmp_path / "study", participant="P001", size=(800, 600), clock=FrameClock(),
                 script=at(START), fps=None,
                 dp_axes=(1, 0, 3))
    st.open_joystick = lambda index: joy
    st.run(max_frames=1500)
    log = read_trial(tmp_path / "study" / "P001" / "01-main-hold")
    assert log.meta["helm"]["axes"] == [1, 0, 3] and log.meta["helm"]["device"] == "joystick"
    assert log.frame.input_n.iloc[5] == pytest.approx(-(0.6 - 0.05) / 0.95)
    r = run_cli("trial", "--dp-axes", "1,1,2")
    assert r.returncode == 2 and "three distinct axis numbers" in r.stderr


def test_unplugged_joystick_pauses_the_dp_trial_until_the_keyboard_takes_over(tmp_path):
    joy = StickJoystick(3, lambda k: (0.0, -0.5, 0.0))
    sched = {**START, 500: [pygame.event.Event(pygame.JOYDEVICEREMOVED, instance_id=0)],
             600: [key(pygame.K_k)], 900: [key(pygame.K_ESCAPE)], 901: [key(pygame.K_y)]}
    st, results, log = run_station(tmp_path, joy, sched, frames=1000)
    tokens = [e["event"] for e in log.meta["events"]]
    assert tokens[:4] == ["device_lost", "pause", "keyboard_fallback", "resume"], tokens
    assert tokens[-1] == "abort"
    lost = next(e["t_s"] for e in log.meta["events"] if e["event"] == "device_lost")
    after = log.frame[log.frame.t_s > lost + 0.1]
    assert (after.X_cmd_N == 0).all()            # the lost stick commands nothing any more
    assert (log.frame[log.frame.t_s < lost].X_cmd_N > 0).all()
