"""A station you can seat a volunteer at: every symptom found by driving the station
as a volunteer would, replayed with posted events in the order a person produces them
(dummy video and audio drivers)."""
import json
import os
import threading

os.environ["SDL_VIDEODRIVER"] = "dummy"
os.environ["SDL_AUDIODRIVER"] = "dummy"

import numpy as np  # noqa: E402
import pygame  # noqa: E402
import pytest  # noqa: E402
from helpers import run_cli, write_protocol  # noqa: E402

from shiphandling.experiments.catalogue import Catalogue  # noqa: E402
from shiphandling.experiments.protocol import load_protocol  # noqa: E402
from shiphandling.experiments.trial_log import read_trial  # noqa: E402
from shiphandling.ui.clock import FrameClock  # noqa: E402
from shiphandling.ui.screens.course import layout  # noqa: E402
from shiphandling.ui.station import State, Station  # noqa: E402

ONE = ('[[block.trial]]\nname = "one"\nship = "A10-10"\nsea = "heavy"\nduration_s = {d}\n'
       'run_in_s = 2.0\ndevice = "{device}"\nfeedback = {feedback}\n{extra}')
START = {70: ["SPACE"], 140: ["SPACE"]}      # instructions, ready (past the 1 s guard)
T0 = 322                                      # first frame of the trial (3 s countdown)


def key(k, down=True, unicode=""):
    return pygame.event.Event(pygame.KEYDOWN if down else pygame.KEYUP, key=k, mod=0,
                              unicode=unicode)


def events(spec):
    """'SPACE' -> KEYDOWN, '-LEFT' -> KEYUP, or a ready pygame event."""
    if isinstance(spec, str):
        up = spec.startswith("-")
        return key(getattr(pygame, f"K_{spec.lstrip('-')}"), down=not up)
    return spec


def at(schedule):
    def script(frame, st):
        for ev in schedule.get(frame, []):
            pygame.event.post(events(ev))
    return script


def make(tmp_path, schedule, trials=None, station_toml="", participant="P001", **kw):
    trials = trials or ONE.format(d=20.0, device="keyboard", feedback="false", extra="")
    study = load_protocol(write_protocol(tmp_path / "p.toml", trials, station_toml))
    return Station(study, tmp_path / "study", participant=participant, size=(800, 600),
                   clock=FrameClock(), script=at(schedule), fps=None, **kw)


def record_states(st, what=lambda s: s.state) -> dict:
    """Frame -> ``what(station)`` after each frame's scripted events are posted."""
    seen = {}

    def watch(frame, s, inner=st.script):
        inner(frame, s)
        seen[frame] = what(s)
    st.script = watch
    return seen


def log_of(tmp_path, name="01-main-one", who="P001"):
    return read_trial(tmp_path / "study" / who / name)


def tokens(log):
    return [e["event"] for e in log.meta["events"]]


def row_at(log, frame):
    """The log row sampled around station frame ``frame`` (60 frames/s, 20 Hz)."""
    return log.frame.iloc[max(0, int((frame - T0) / 3))]


# ------------------------------------------------------------------ inputs
def test_clicking_the_wheel_then_keys_still_steers(tmp_path):
    """A click on the wheel used to switch the helm to the mouse for good: ~90 key
    presses later did nothing."""
    wheel = layout((800, 600))["wheel"]
    c, r = wheel.center, min(wheel.w, wheel.h) * 0.3
    drag = [pygame.event.Event(pygame.MOUSEBUTTONDOWN, button=1, pos=(c[0], c[1] - r)),
            pygame.event.Event(pygame.MOUSEMOTION, pos=(c[0] + 5, c[1] - r), buttons=(1, 0, 0),
                               rel=(5, 0)),
            pygame.event.Event(pygame.MOUSEBUTTONUP, button=1, pos=(c[0] + 5, c[1] - r))]
    st = make(tmp_path, {**START, 400: drag, 500: ["LEFT"], 620: ["-LEFT"]})
    st.run(max_frames=700)
    log = log_of(tmp_path)
    before, after = row_at(log, 495).helm_cmd_deg, row_at(log, 615).helm_cmd_deg
    assert after == pytest.approx(before - 2 * 10.0, abs=0.6)     # 2 s of LEFT at 10 deg/s
    assert tokens(log)[:2] == ["input_mouse", "input_keyboard"]   # the switches are logged


def test_a_key_released_in_the_abort_dialog_reaches_the_helm(tmp_path):
    """Hold LEFT, ESC, release LEFT, N: the helm used to run on to 35 deg port."""
    st = make(tmp_path, {**START, 400: ["LEFT"], 460: ["ESCAPE"], 500: ["-LEFT"], 540: ["n"]})
    st.run(max_frames=800)
    log = log_of(tmp_path)
    assert tokens(log)[:3] == ["abort_dialog", "pause", "resume"]
    held = row_at(log, 458).helm_cmd_deg
    assert held == pytest.approx(-10.0, abs=0.6)
    assert log.frame.helm_cmd_deg.iloc[-1] == pytest.approx(held, abs=1e-9)   # no phantom key


def test_keys_held_when_the_dialog_opens_are_cleared(tmp_path):
    """The KEYUP may never come (released while another window had the keys): pausing
    forgets held keys, so the helm does not run on after the resume."""
    st = make(tmp_path, {**START, 400: ["RIGHT"], 460: ["p"], 520: ["p"]})
    st.run(max_frames=800)
    log = log_of(tmp_path)
    assert log.frame.helm_cmd_deg.iloc[-1] == pytest.approx(row_at(log, 458).helm_cmd_deg,
                                                            abs=1e-9)


class Stick:
    def __init__(self, value=0.4):
        self.value = value

    def get_axis(self, i):
        return self.value

    def get_numaxes(self):
        return 1

    def get_name(self):
        return "fake wheel"

    def get_instance_id(self):
        return 0


def test_a_joystick_unplugged_while_paused_refuses_resume(tmp_path):
    """Unplugged in the pause, then P: the helm used to be dead after the resume."""
    trials = ONE.format(d=20.0, device="joystick", feedback="false", extra="")
    removed = pygame.event.Event(pygame.JOYDEVICEREMOVED, instance_id=0)
    st = make(tmp_path, {**START, 400: ["p"], 430: [removed], 460: ["p"], 500: ["k"]},
              trials=trials)
    st.open_joystick = lambda index: Stick()
    states = record_states(st)
    st.run(max_frames=700)
    assert states[470] == State.DEVICE_LOST          # P did not resume a dead helm
    assert states[520] == State.RUNNING              # K continued on the keyboard
    t = tokens(log_of(tmp_path))
    assert t[:4] == ["pause", "device_lost", "keyboard_fallback", "resume"], t


def test_a_joystick_asked_for_and_absent_is_said_and_logged(tmp_path):
    """The course screen used to fall back to the keyboard silently (nothing logged;
    the message appeared on the next trial's ready screen)."""
    trials = ONE.format(d=20.0, device="joystick", feedback="false", extra="")
    st = make(tmp_path, {**START}, trials=trials)
    st.open_joystick = lambda index: None
    frames = {}

    def grab(frame, s, inner=st.script):
        inner(frame, s)
        if frame == 400:
            s.draw()
            frames["view"] = pygame.surfarray.array3d(s.screen)[:, :layout((800, 600))["view"].bottom]
    st.script = grab
    st.run(max_frames=450)
    log = log_of(tmp_path)
    assert log.meta["helm"]["device_note"] == "no joystick found: steering with the keyboard"
    assert log.frame.event.iloc[0] == "keyboard_fallback" and tokens(log)[0] == "keyboard_fallback"
    alert = np.all(np.abs(frames["view"] - np.array([255, 150, 40])) < 30, axis=2)
    assert alert.sum() > 50                          # the note is on the trial screen


def test_losing_the_window_focus_pauses_and_is_logged(tmp_path):
    st = make(tmp_path, {**START, 400: ["RIGHT", pygame.event.Event(pygame.WINDOWFOCUSLOST)],
                         500: ["SPACE"]})
    st.run(max_frames=700)
    log = log_of(tmp_path)
    t = tokens(log)
    assert t[:3] == ["focus_lost", "pause", "resume"], t
    pause = log.meta["pauses"][0]
    assert pause["reason"] == "focus_lost" and pause["duration_s"] == pytest.approx(100 / 60, abs=0.05)
    assert log.frame.helm_cmd_deg.max() < 0.6        # RIGHT was held for an instant only


def test_a_key_held_through_the_resume_steers(tmp_path, monkeypatch):
    """RIGHT pressed during a pause and held through SPACE was ignored until pressed
    again (the keyboard's state is read at the resume; posted events do not change what
    the dummy driver says is held, so it is given here)."""
    frames = {"n": 0}

    class Held:
        def __getitem__(self, k):
            return k == pygame.K_RIGHT and 430 <= frames["n"] < 560
    monkeypatch.setattr(pygame.key, "get_pressed", lambda: Held())
    st = make(tmp_path, {**START, 400: ["p"], 430: ["RIGHT"], 470: ["SPACE"], 560: ["-RIGHT"]})
    record_states(st, lambda s: frames.__setitem__("n", s.frame))
    st.run(max_frames=700)
    log = log_of(tmp_path)
    assert tokens(log)[:2] == ["pause", "resume"]
    resumed = log.meta["pauses"][0]["t_s"]
    assert log.frame.helm_cmd_deg[log.frame.t_s < resumed].abs().max() < 0.1
    assert log.frame.helm_cmd_deg[log.frame.t_s > resumed].max() > 5     # it steered


def test_start_utc_plus_wall_s_is_the_utc_time_of_samples_and_events(tmp_path):
    """start_utc was stamped when the countdown began (about 3 s early) and the samples'
    wall_s left the pauses out while the events' included them, so video or physiology
    aligned by start_utc + wall_s was off by seconds. Run in real time at 60 frames/s:
    the UTC instants taken beside the station match within a frame."""
    import time
    from datetime import datetime, timezone

    seen = {}

    def stamp(frame, s):
        if frame in (400, 460, 500):
            seen[frame] = datetime.now(timezone.utc)
    st = Station(load_protocol(write_protocol(tmp_path / "p.toml", ONE.format(
        d=20.0, device="keyboard", feedback="false", extra=""))), tmp_path / "study",
        participant="P001", size=(800, 600), clock=time.monotonic, fps=60,
        script=at({**START, 400: ["p"], 460: ["SPACE"]}))
    record_states(st, lambda s: stamp(s.frame, s))
    st.run(max_frames=520)
    log = log_of(tmp_path)
    start = datetime.fromisoformat(log.meta["start_utc"])
    assert datetime.fromisoformat(log.meta["opened_utc"]) < start
    events = {e["event"]: e for e in log.meta["events"]}
    frame = 1 / 60
    for token, at_frame in (("pause", 400), ("resume", 460)):
        when = (start - seen[at_frame]).total_seconds() + events[token]["wall_s"]
        assert abs(when) < 2.5 * frame, (token, when)
    last = log.frame.dropna(subset=["wall_s"]).iloc[-1]      # a sample after the pause
    assert last.wall_s > last.t_s + 0.5                     # the pause is in its wall_s
    assert abs((start - seen[500]).total_seconds() + last.wall_s) < 0.5


def test_a_dialog_is_a_solid_panel_nothing_shows_through(tmp_path):
    """The abort dialog was text on a 150-alpha shade: the dial graduations showed
    through it. Drawn over two different backgrounds, its panel is the same pixels."""
    from shiphandling.ui.station import alert_panel

    st = make(tmp_path, {**START, 400: ["ESCAPE"]})
    grabs = []

    def grab(s):
        if s.frame != 420 or s.state != State.CONFIRM_ABORT:
            return
        panel = alert_panel(*s.screen.get_size()).inflate(-24, -24)    # inside the corners
        own = s.draw_trial
        rng = np.random.default_rng(1)
        for background in (own, lambda: pygame.surfarray.blit_array(
                s.screen, rng.integers(0, 255, (*s.screen.get_size(), 3)))):
            s.draw_trial = background
            s.draw()
            grabs.append(pygame.surfarray.array3d(s.screen.subsurface(panel)).copy())
        s.draw_trial = own
    record_states(st, grab)
    st.run(max_frames=430)
    assert len(grabs) == 2 and np.array_equal(grabs[0], grabs[1])


def test_a_focus_lost_during_the_countdown_starts_the_trial_paused(tmp_path):
    """SPACE, SPACE, and half a second into the countdown another window takes the
    focus: the trial ran with a dead keyboard (helm 0 in every row, no focus_lost, no
    pause). It must start paused, logged, and run only once the volunteer is back."""
    st = make(tmp_path, {**START, 170: [pygame.event.Event(pygame.WINDOWFOCUSLOST)],
                         450: [pygame.event.Event(pygame.WINDOWFOCUSGAINED)],
                         520: ["SPACE"], 560: ["RIGHT"], 640: ["-RIGHT"]})
    states = record_states(st)
    st.run(max_frames=900)
    assert states[400] == State.PAUSED               # after the countdown, still away
    log = log_of(tmp_path)
    t = tokens(log)
    assert t[:3] == ["focus_lost", "pause", "resume"], t
    pause = log.meta["pauses"][0]
    assert pause["reason"] == "focus_lost" and pause["t_s"] == 0.0
    assert pause["duration_s"] == pytest.approx((520 - T0) / 60, abs=0.05)
    assert log.frame.helm_cmd_deg.max() > 1.0          # the keyboard steered once back


def test_a_focus_lost_without_an_event_pauses_the_trial(tmp_path):
    """The window system says the focus is elsewhere though no event came: checked every
    frame, the running trial pauses."""
    frames = {"n": 0}

    def probe():
        return not 400 <= frames["n"] < 450

    st = make(tmp_path, {**START, 500: ["SPACE"]}, focus_probe=probe)

    def count(frame, s, inner=st.script):
        frames["n"] = frame
        inner(frame, s)
    st.script = count
    st.run(max_frames=700)
    log = log_of(tmp_path)
    assert tokens(log)[:3] == ["focus_lost", "pause", "resume"]
    assert log.meta["pauses"][0]["t_s"] == pytest.approx((400 - T0) / 60, abs=0.1)


def test_space_pressed_as_a_trial_ends_does_not_skip_the_feedback(tmp_path):
    trials = ONE.format(d=5.0, device="keyboard", feedback="true", extra="")
    end = T0 + 5 * 60
    st = make(tmp_path, {**START, **{f: ["SPACE"] for f in range(end - 5, end + 30)}},
              trials=trials)
    seen = {}

    def watch(frame, s, inner=st.script):
        inner(frame, s)
        seen[frame] = s.state
    st.script = watch
    st.run(max_frames=end + 40)
    assert seen[end + 35] == State.FEEDBACK


# --------------------------------------------------------------- provenance
def test_every_event_has_simulated_and_wall_time(tmp_path):
    st = make(tmp_path, {**START, 400: ["p"], 460: ["p"], 600: ["ESCAPE"], 640: ["y"]})
    st.run(max_frames=700)
    log = log_of(tmp_path)
    assert all({"t_s", "wall_s", "event"} <= set(e) for e in log.meta["events"])
    assert [p["reason"] for p in log.meta["pauses"]] == ["pause", "abort_dialog"]
    assert log.meta["pause_total_s"] == pytest.approx((60 + 40) / 60, abs=0.05)


def test_a_rerun_after_an_abort_is_announced_and_chosen_by_the_experimenter(tmp_path):
    first = make(tmp_path, {**START, 400: ["ESCAPE"], 410: ["y"]})
    first.run(max_frames=450)
    old = log_of(tmp_path)
    assert old.status == "aborted"
    seen = {}
    second = make(tmp_path, {70: ["SPACE"], 140: ["n"], 210: ["SPACE"]})

    def watch(frame, s, inner=second.script):
        inner(frame, s)
        seen[frame] = s.state
    second.script = watch
    second.run(max_frames=700)
    assert seen[100] == State.RERUN                   # announced, not rerun silently
    new = log_of(tmp_path)
    rerun = new.meta["rerun"]
    assert rerun["disturbance"] == "new" and rerun["previous_status"] == "aborted"
    assert new.meta["spec"]["seed"] == rerun["seed"] != rerun["previous_seed"]
    assert not np.array_equal(new.frame.disturbance_radps.to_numpy()[:100],
                              old.frame.disturbance_radps.to_numpy()[:100])
    kept = read_trial(tmp_path / "study" / "P001" / "01-main-one.incomplete-1")
    assert kept.status == "aborted"                   # the earlier attempt is kept


def test_the_practice_trial_can_be_repeated(tmp_path):
    trials = ('[[block]]\nname = "practice"\npractice = true\n' + ONE.format(
        d=5.0, device="keyboard", feedback="false", extra="").replace('"one"', '"warm-up"')
              + '[[block]]\nname = "main"\n' + ONE.format(d=5.0, device="keyboard",
                                                         feedback="false", extra=""))
    path = tmp_path / "p.toml"
    path.write_text('[study]\nname = "t"\n' + trials)
    end = T0 + 5 * 60
    st = Station(load_protocol(path), tmp_path / "study", participant="P001", size=(800, 600),
                 clock=FrameClock(), fps=None,
                 script=at({**START, end + 80: ["r"], end + 150: ["SPACE"]}))
    st.run(max_frames=end + 700)
    folders = sorted(p.name for p in (tmp_path / "study" / "P001").iterdir() if p.is_dir())
    assert folders[:2] == ["01-practice-warm-up", "01-practice-warm-up-repeat1"]
    assert log_of(tmp_path, "01-practice-warm-up-repeat1").status == "complete"


# -------------------------------------------------------------- questionnaires
STATION = '[station]\nquestionnaires = ["tlx", "handling"]\ntlx_pairwise = true\n' \
          'participant_form = ["age_band", "handedness", "note"]\n'


def answers_script(end):
    """Form: age 20-29 (2), handedness skipped (S), note typed; TLX all six with RIGHT
    presses; 15 pairs (always the first); handling: yes, yes, no -> band 4-6, rating 5."""
    f, plan = 70, {}

    def add(*evs, gap=70):
        nonlocal f
        plan[f] = list(evs)
        f += gap
    add("2")
    add("s")
    add(*[key(ord(c), unicode=c) for c in "ok"], "RETURN")
    add("SPACE")                                           # instructions
    add("SPACE")                                           # ready
    f = end + 80
    for i in range(6):
        add(*(["RIGHT"] * (i + 1)), "DOWN", gap=2)         # ratings 55, 60, ..., 80
    f += 70
    add("RETURN")
    for _ in range(15):
        add("1")
    add("1")
    add("1")
    add("2")
    add("5")                                               # rating 5 (its own key)
    return plan


def test_questionnaires_and_the_participant_form(tmp_path):
    trials = ONE.format(d=5.0, device="keyboard", feedback="false", extra="")
    start = 70 * 5
    end = start + 183 + 5 * 60
    st = make(tmp_path, answers_script(end), trials=trials, station_toml=STATION)
    st.run(max_frames=end + 80 + 12 + 70 * 22)
    log = log_of(tmp_path)
    q = log.meta["questionnaires"]
    ratings = q["tlx"]["ratings"]
    assert list(ratings.values()) == [55, 60, 65, 70, 75, 80]
    assert q["tlx"]["raw"] == pytest.approx(67.5)
    assert sum(q["tlx"]["weights"].values()) == 15 and q["tlx"]["weights"]["mental"] == 5
    assert q["tlx"]["weighted"] == pytest.approx(sum(w * ratings[k] for k, w in
                                                     q["tlx"]["weights"].items()) / 15)
    assert q["handling"]["rating"] == 5
    assert q["handling"]["answers"] == {"controllable": True, "adequate": True, "satisfactory": False}
    row = Catalogue(tmp_path / "study").frame().iloc[0]
    assert row.tlx_raw == pytest.approx(67.5) and row.handling_rating == 5
    form = json.loads((tmp_path / "study" / "P001" / "participant.json").read_text())
    assert form["answers"] == {"age_band": "20-29", "handedness": "skipped", "note": "ok"}
    assert "age_band" not in json.dumps(log.meta)           # not in the trial's log
    # and the study report shows them
    r = run_cli("analyze", tmp_path / "study", "--report", tmp_path / "rep", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)[0]["tlx_raw"] == pytest.approx(67.5)
    page = (tmp_path / "rep" / "index.html").read_text()
    assert "workload and handling ratings" in page and (tmp_path / "rep" / "ratings.png").exists()


@pytest.mark.parametrize("tree, key_, rating", [(("1", "2"), "7", 7), (("1", "2"), "9", 9),
                                                (("2",), "0", 10), (("1", "1", "1"), "3", 3)])
def test_a_rating_is_chosen_by_its_own_number(tree, key_, rating):
    """The 7-9 page numbered its options twice ("1   7: Major deficiencies"): 7 did
    nothing and 1 meant 7."""
    from shiphandling.ui.screens.questionnaire import QuestionnaireFlow

    pygame.display.init()
    flow = QuestionnaireFlow(["handling"])
    size = (800, 600)
    for k in (*tree, key_):
        flow.handle_event(key(getattr(pygame, f"K_{k}")), size)
    assert flow.record()["handling"]["rating"] == rating
    other = QuestionnaireFlow(["handling"])
    for k in ("1", "2", "1"):                      # band 7-9: 1 is not a rating there
        other.handle_event(key(getattr(pygame, f"K_{k}")), size)
    assert "handling" not in other.record()


def test_a_restart_keeps_the_participant_s_answers_and_an_edit_adds_a_version(tmp_path):
    """Session 1 answered the form; session 2 (same person, to rerun a trial) asked it
    again from "About you (1 of 3)" and what was answered replaced participant.json:
    pressing S through it turned every answer into "skipped". Now the form is asked once
    per participant; F at the instructions asks it again on purpose, and the new version
    keeps what it skipped from the earlier one, with the earlier one in the history."""
    trials = ONE.format(d=5.0, device="keyboard", feedback="false", extra="")
    form = {70: ["3"], 140: ["1"], 210: [*[key(ord(c), unicode=c) for c in "calm"], "RETURN"]}
    first = make(tmp_path, form, trials=trials, station_toml=STATION)
    first.run(max_frames=300)
    path = tmp_path / "study" / "P001" / "participant.json"
    assert json.loads(path.read_text())["answers"] == {"age_band": "30-39", "handedness": "right",
                                                       "note": "calm"}
    second = make(tmp_path, {}, trials=trials, station_toml=STATION)
    states = record_states(second)
    second.run(max_frames=100)
    assert states[5] == State.INSTRUCTIONS and State.FORM not in states.values()
    edit = {70: ["f"], 140: ["s"], 210: ["2"], 280: ["RETURN"]}
    third = make(tmp_path, edit, trials=trials, station_toml=STATION)
    third.run(max_frames=360)
    third.wait_io()
    stored = json.loads(path.read_text())
    assert stored["answers"] == {"age_band": "30-39", "handedness": "left", "note": "calm"}
    assert [v["answers"]["handedness"] for v in stored["history"]] == ["right"]


def test_a_stray_enter_answers_nothing(tmp_path):
    """The first choice of every list was pre-selected, so ENTER answered "under 20"."""
    trials = ONE.format(d=5.0, device="keyboard", feedback="false", extra="")
    st = make(tmp_path, {70: ["RETURN"], 140: ["RETURN"], 210: ["DOWN", "RETURN"]},
              trials=trials, station_toml=STATION)
    states = record_states(st, lambda s: (s.state, dict(s.flow.answers) if s.flow else None))
    st.run(max_frames=260)
    assert states[200] == (State.FORM, {})                       # two ENTERs: still question 1
    assert states[250][1] == {"age_band": "under 20"}            # DOWN then ENTER chooses


def test_a_skipped_questionnaire_is_recorded_as_skipped(tmp_path):
    trials = ONE.format(d=5.0, device="keyboard", feedback="false", extra="")
    end = T0 + 5 * 60
    st = make(tmp_path, {**START, end + 80: ["s"], end + 160: ["s"]}, trials=trials,
              station_toml='[station]\nquestionnaires = ["tlx", "handling"]\n')
    st.run(max_frames=end + 250)
    q = log_of(tmp_path).meta["questionnaires"]
    assert q["tlx"] == {"skipped": True} and q["handling"]["skipped"] is True


# ------------------------------------------------------------- what is seen
def drawn_texts(monkeypatch):
    import shiphandling.ui.drawing.instruments as ins

    seen = []
    real = ins._render

    def render(msg, size, color, bold):
        seen.append((msg, size))
        return real(msg, size, color, bold)
    monkeypatch.setattr(ins, "_render", render)
    ins._render.cache_clear = real.cache_clear
    return seen


def test_no_text_below_2_5_percent_of_the_screen_and_no_internals(tmp_path, monkeypatch):
    from shiphandling.ui.screenshots import render_screens

    real = __import__("shiphandling.ui.drawing.instruments", fromlist=["_render"])._render
    real.cache_clear()
    seen = drawn_texts(monkeypatch)
    study = load_protocol(write_protocol(tmp_path / "p.toml", ONE.format(
        d=60.0, device="keyboard", feedback="true", extra='course_deg = [[0.0, 0.0], [30.0, 10.0]]\n')))
    render_screens(study, tmp_path / "shots", sizes=((1024, 768),))
    assert min(size for _, size in seen) >= round(0.025 * 768)
    words = " ".join(m for m, _ in seen).lower()
    for internal in ("rms", "fig.", "(practice)", str(tmp_path).lower(), "one   ("):
        assert internal not in words, internal
    assert "new course 010.0" in words                  # the course-change cue was shown


def test_the_rate_of_turn_scale_is_the_study_s_for_every_ship(tmp_path):
    trials = ONE.format(d=5.0, device="keyboard", feedback="false", extra="") + ONE.format(
        d=5.0, device="keyboard", feedback="false", extra="").replace('"one"', '"two"').replace(
        "A10-10", "D5-5'")
    study = load_protocol(write_protocol(tmp_path / "p.toml", trials,
                                         "[station]\nrot_scale_degpm = 90\n"))
    from shiphandling.ui.screens.course import CourseKeepingScreen

    st = Station(study, tmp_path / "s", participant="P1", size=(800, 600), fps=None)
    scales = {CourseKeepingScreen(st.context, s).rot_range for s in st.specs}
    assert scales == {90.0}


def test_a_protocol_can_hide_instruments(tmp_path, monkeypatch):
    import shiphandling.ui.screens.course as screen

    drawn = []
    for name in ("draw_forward_view", "draw_compass", "draw_rudder_indicator", "draw_wheel",
                 "draw_heading_error", "draw_rot_indicator"):
        monkeypatch.setattr(screen, name, lambda *a, _n=name, **k: drawn.append(_n))
    trials = ONE.format(d=5.0, device="keyboard", feedback="false",
                        extra='instruments = ["compass", "rudder"]\n')
    st = make(tmp_path, {**START}, trials=trials)
    st.run(max_frames=400)
    assert set(drawn) == {"draw_compass", "draw_rudder_indicator"}


def test_the_dp_allocator_is_hidden_from_the_volunteer(tmp_path, monkeypatch):
    seen = drawn_texts(monkeypatch)
    trials = ('[[block.trial]]\nname = "qp-60"\nkind = "dp"\nallocator = "qp"\nsector_deg = 60.0\n'
              'weather = "moderate"\nduration_s = 5.0\nrun_in_s = 1.0\nfeedback = true\n')
    st = make(tmp_path, {**START}, trials=trials)
    st.run(max_frames=T0 + 5 * 60 + 40)
    words = " ".join(m for m, _ in seen).lower()
    assert "qp" not in words and "allocator" not in words
    assert "wind" in words and "current" in words and "speed" in words
    log = log_of(tmp_path, "01-main-qp-60")
    assert log.meta["allocator"] == "qp 60"               # still logged


# ---------------------------------------------------------------- sound, I/O
def test_sound_cues(tmp_path, monkeypatch):
    from shiphandling.ui.sound import Sounds

    played = []
    monkeypatch.setattr(Sounds, "play", lambda self, cue: played.append(cue))
    trials = ONE.format(d=12.0, device="keyboard", feedback="false",
                        extra='course_deg = [[0.0, 0.0], [11.0, 10.0]]\n')
    st = make(tmp_path, {**START}, trials=trials)
    assert st.sounds.available
    st.run(max_frames=T0 + 12 * 60 + 30)
    assert played == ["countdown"] * 3 + ["start", "course_change", "course_change", "end"]
    assert "course_change" in tokens(log_of(tmp_path))


def test_without_an_audio_device_the_station_is_silent_and_says_so(tmp_path):
    import subprocess
    import sys

    from helpers import ROOT
    code = ("import os; os.environ['SDL_VIDEODRIVER'] = 'dummy'; "
            "os.environ['SDL_AUDIODRIVER'] = 'no-such-driver'\n"
            "from shiphandling.ui.sound import Sounds\nfrom shiphandling.experiments.station_settings import StationSettings\n"
            "s = Sounds(StationSettings()); print(s.available, s.note); s.play('start')")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0 and "False no audio device" in r.stdout, r.stderr


def test_no_disk_io_on_the_frame_loop_thread_during_a_trial(tmp_path, monkeypatch):
    calls = []
    real_fsync, real_replace = os.fsync, os.replace
    main = threading.main_thread()

    def spy(name, fn):
        def wrapped(*a, **k):
            calls.append((name, threading.current_thread() is main, st.state))
            return fn(*a, **k)
        return wrapped
    st = make(tmp_path, {**START, 400: ["p"], 460: ["p"]})
    monkeypatch.setattr(os, "fsync", spy("fsync", real_fsync))
    monkeypatch.setattr(os, "replace", spy("replace", real_replace))
    st.run(max_frames=T0 + 20 * 60 + 60)
    assert log_of(tmp_path).status == "complete"
    assert calls and not [c for c in calls if c[1]], [c for c in calls if c[1]][:5]


def test_a_catalogue_locked_by_another_process_does_not_stall_the_frames(tmp_path):
    """The old frame loop wrote the catalogue itself when a trial ended (and fsynced the
    log every 0.5 s): another process holding the catalogue (a batch, analyze) stalled
    the screen for as long as it held it."""
    import subprocess
    import sys
    import time

    from helpers import ROOT
    st = make(tmp_path, {**START}, trials=ONE.format(d=5.0, device="keyboard",
                                                     feedback="false", extra=""))
    end = T0 + 5 * 60
    stamps = []
    holder = {}

    def script(frame, s, inner=st.script):
        inner(frame, s)
        stamps.append(time.perf_counter())
        if frame == end - 30:           # lock the catalogue for 3 s around the trial's end
            holder["p"] = subprocess.Popen([sys.executable, "-c", (
                "import sqlite3, sys, time; db = sqlite3.connect(sys.argv[1], isolation_level=None); "
                "db.execute('BEGIN IMMEDIATE'); print('locked', flush=True); time.sleep(3)"),
                str(tmp_path / "study" / "catalogue.sqlite")], cwd=ROOT, stdout=subprocess.PIPE,
                text=True)
            holder["p"].stdout.readline()
    st.script = script
    t0 = time.perf_counter()
    st.run(max_frames=end + 200)
    frames = np.diff(stamps[end - 20:end + 150])
    holder["p"].wait(30)
    assert frames.max() < 0.1, frames.max()             # no frame waited for the lock
    assert time.perf_counter() - t0 > 2.5                # the close() did wait for it
    assert Catalogue(tmp_path / "study").frame().status.tolist() == ["complete"]


def test_readouts_use_port_and_starboard_and_trial_lengths_read_naturally():
    """The rudder readout used signs (+7.3 deg) where the helm and the bridge use P/S,
    and a 40-s trial was "about 1 minute(s)"."""
    from shiphandling.ui.drawing.instruments import port_stbd
    from shiphandling.ui.station import duration_words

    assert port_stbd(7.3)[0] == "STBD" and port_stbd(-0.2)[0] == "PORT" and port_stbd(0.0)[0] == "MID"
    assert [duration_words(s) for s in (40.0, 45.0, 60.0, 120.0, 600.0)] == [
        "about 40 seconds", "about 40 seconds", "about 60 seconds", "about 2 minutes",
        "about 10 minutes"]


# ------------------------------------------------------------------- the window
def test_the_window_fits_the_work_area_with_its_frame(tmp_path, capsys):
    """At 1280x800 under a window manager a 1280x800 window lost its bottom 40 px (the
    status line) to the title bar. The station asks SDL for the work area and the frame
    (here a 40-px title bar and 2-px sides, injected) and opens a window that fits, its
    status line inside the screen; the note says why."""
    from shiphandling.ui.window import fitted

    screen_h, frame = 800, (40, 2, 0, 2)          # top, left, bottom, right
    probe = lambda display: ((0, 0, 1280, screen_h), frame)  # noqa: E731
    st = make(tmp_path, {}, window_probe=probe)
    st.screen = pygame.display.get_surface()
    assert st.screen.get_size() == (800, 600)     # 800x600 fits: left as asked
    pygame.display.quit()
    st = Station(st.study, tmp_path / "study2", participant="P001", size=(1280, 800),
                 clock=FrameClock(), script=at({}), fps=None, window_probe=probe)
    w, h = pygame.display.get_surface().get_size()
    assert (w, h) == (1276, 760)
    assert frame[0] + h + frame[2] <= screen_h    # the whole window, frame included, shows
    status = layout((w, h))["status"]
    assert status.bottom <= h and status.top >= 0.9 * h
    assert "1276x760 instead of 1280x800" in capsys.readouterr().err
    assert fitted((1280, 800), (0, 0, 1920, 1080), frame) is None
    fit = fitted((1280, 800), (0, 30, 1280, 770), (0, 0, 0, 0))      # a 30-px top panel
    assert fit.size == (1280, 770) and fit.position == (0, 30)


def test_the_course_change_cue_is_a_large_solid_alert_clear_of_the_instruments(monkeypatch):
    """The course-change banner was minimum-size orange text on a shade over the sky:
    easy to miss without sound. Now a solid alert panel (the same pixels over any
    background), its text at least 1.8 times the smallest text, and clear of the compass,
    rudder and heading-error instruments a volunteer needs when the course changes."""
    import shiphandling.ui.drawing.instruments as ins

    pygame.font.init()
    monkeypatch.setattr(ins, "_MIN_TEXT", [ins.min_text()])     # restored after the test
    surface = pygame.Surface((1024, 768))
    ins.set_min_text(surface.get_height())
    rects = layout(surface.get_size())
    panel = ins.cue_panel(rects["view"]).inflate(-24, -24)
    grabs = []
    rng = np.random.default_rng(2)
    for _ in range(2):
        pygame.surfarray.blit_array(surface, rng.integers(0, 255, (1024, 768, 3)))
        ins.draw_banner(surface, rects["view"], "NEW COURSE 030.0° IN 4 s")
        grabs.append(pygame.surfarray.array3d(surface.subsurface(panel)).copy())
    assert np.array_equal(grabs[0], grabs[1])
    seen = drawn_texts(monkeypatch)
    ins._render.cache_clear()
    ins.draw_banner(surface, rects["view"], "NEW COURSE 030.0° IN 4 s")
    assert seen and seen[0][1] >= 1.8 * ins.min_text()
    for name in ("compass", "rudder", "heading_error", "rot", "wheel"):
        assert not ins.cue_panel(rects["view"]).colliderect(rects[name]), name


def test_the_rate_of_turn_scale_ends_say_port_and_starboard(monkeypatch):
    import shiphandling.ui.drawing.instruments as ins

    pygame.font.init()
    seen = drawn_texts(monkeypatch)
    ins._render.cache_clear()
    ins._LAYERS.clear()                  # the scale is a cached layer: draw it afresh
    surface = pygame.Surface((1024, 768))
    ins.draw_rot_indicator(surface, pygame.Rect(700, 500, 300, 180), 12.0, 60.0)
    words = [m for m, _ in seen]
    assert "P 60" in words and "60 S" in words and "30" in words


def test_with_no_audio_device_the_screen_says_the_sound_is_off(tmp_path, monkeypatch):
    """No audio device: the errors went to stderr and nothing on screen said the
    sound was off (the course-change and end cues are then silent)."""
    seen = drawn_texts(monkeypatch)
    st = make(tmp_path, {**START})
    st.sounds.available, st.sounds.note = False, "no audio device (test): the station runs silently"
    run_until_running(st, frames=10)
    assert any("SOUND OFF" in m for m, _ in seen)
    seen.clear()
    (tmp_path / "b").mkdir()
    st2 = make(tmp_path / "b", {**START})
    run_until_running(st2, frames=10)
    assert any("SOUND OFF" in m for m, _ in seen) == (not st2.sounds.available)


def run_until_running(st, frames: int, cap: int = T0 + 6000) -> None:
    """Run the station until its trial has drawn ``frames`` frames (the log is opened on
    the I/O thread: on a busy machine the trial starts later than frame T0)."""
    inner, running = st.script, [0]

    def script(frame, s):
        inner(frame, s)
        running[0] += s.state == State.RUNNING
        if running[0] > frames:
            s.running = False
    st.script = script
    st.run(max_frames=cap)
    assert running[0] > frames, "the trial never started"


PRACTICE_THEN_MAIN = '''[study]
name = "t"
order_seed = 1
[station]
questionnaires = ["tlx", "handling"]
{station_extra}
[[block]]
name = "practice"
practice = true
{practice_extra}
[[block.trial]]
name = "warm-up"
ship = "A10-10"
duration_s = 5.0
run_in_s = 2.0
device = "keyboard"
[[block]]
name = "main"
{main_extra}
[[block.trial]]
name = "one"
ship = "A10-10"
duration_s = 5.0
run_in_s = 2.0
device = "keyboard"
'''


def _study(tmp_path, practice_extra="", main_extra="", station_extra=""):
    path = tmp_path / "p.toml"
    path.write_text(PRACTICE_THEN_MAIN.format(practice_extra=practice_extra,
                                              main_extra=main_extra,
                                              station_extra=station_extra))
    return load_protocol(path)


def test_questionnaires_are_per_block_and_practice_asks_none(tmp_path):
    """Practice trials got the full TLX, its 15 pairs and the handling rating (the
    questionnaires were study-wide only)."""
    study = _study(tmp_path)
    practice, main = study.trials_for("P001")
    assert study.questionnaires_for(practice) == ()
    assert study.questionnaires_for(main) == ("tlx", "handling")
    study = _study(tmp_path, practice_extra='questionnaires = ["handling"]',
                   main_extra="questionnaires = []")
    practice, main = study.trials_for("P001")
    assert study.questionnaires_for(practice) == ("handling",)
    assert study.questionnaires_for(main) == ()
    from shiphandling.experiments.protocol import ProtocolError
    with pytest.raises(ProtocolError, match=r"block\[2\] 'main': questionnaires must be"):
        _study(tmp_path, main_extra='questionnaires = ["nasa"]')


def test_the_station_asks_nothing_after_a_practice_trial(tmp_path):
    study = _study(tmp_path)
    st = Station(study, tmp_path / "study", participant="P001", size=(800, 600),
                 clock=FrameClock(), script=at({**START}), fps=None)
    states = record_states(st)
    st.run(max_frames=T0 + 5 * 60 + 200)
    after = [s for f, s in sorted(states.items()) if f > T0 + 5 * 60]
    assert State.QUESTIONNAIRE not in after and State.RUNNING not in after[:1]
    assert "questionnaires" not in log_of(tmp_path, "01-practice-warm-up").meta


def test_the_previous_trial_s_score_has_its_unit_and_survives_a_restart(tmp_path, monkeypatch):
    """The feedback's "(your previous trial: 1.50)" had no unit, and a restart of the
    station (to rerun a trial, or the next day) lost it."""
    one = ONE.format(d=5.0, device="keyboard", feedback="true", extra="")
    first = make(tmp_path, {**START}, trials=one)
    first.run(max_frames=T0 + 5 * 60 + 150)
    shown = first.results[0]["rms_heading_deg"]
    assert np.isfinite(shown)
    assert log_of(tmp_path).meta["station_score"] == {"name": "rms_heading_deg", "value": shown}
    two = one + '[[block.trial]]\nname = "two"\nship = "A10-10"\nsea = "heavy"\n' \
                'duration_s = 5.0\nrun_in_s = 2.0\ndevice = "keyboard"\nfeedback = true\n'
    seen = drawn_texts(monkeypatch)
    second = make(tmp_path, {**START}, trials=two)
    second.run(max_frames=T0 + 5 * 60 + 150)
    assert [r["trial"] for r in second.results] == ["two"]
    assert f"(your previous trial: {shown:.2f}°)" in [m for m, _ in seen]


def test_the_predictor_s_legend_says_what_the_circle_means(monkeypatch):
    """"circle: in 10 s" under the heading-error scale was cryptic: the legend is now the
    circle itself and "10 s ahead"."""
    import shiphandling.ui.drawing.instruments as ins

    pygame.font.init()
    seen = drawn_texts(monkeypatch)
    ins._render.cache_clear()
    ins._LAYERS.clear()
    ins.draw_heading_error(pygame.Surface((1024, 768)), pygame.Rect(700, 300, 320, 200), -5.9, 0.1)
    words = [m for m, _ in seen]
    assert "10 s ahead" in words and not any(w.startswith("circle") for w in words)
