"""The station: one participant's session as a small state machine (ui.station.states)
around the one trial life cycle headless runs use too (experiments.trial_run).

Flow (driven by the protocol): participant id -> participant form (optional) ->
instructions -> for each trial: ready (the experimenter first chooses how to rerun a
trial started before and not finished) -> countdown -> trial -> questionnaires
(optional) -> feedback (optional, with the previous trial's score) -> rest -> ... ->
end. SPACE starts and continues, P pauses (simulated time stops, logged), ESC asks and
then aborts the trial (log kept, status aborted) or ends the session between trials; R
after a practice trial repeats it. An unplugged joystick pauses the trial (SPACE with
it back, or K for the keyboard); so does a lost window focus, checked every frame
(ui.station.focus), also during the countdown. Keys in the first INPUT_GUARD_S of a
between-trial screen are ignored, so a key held as a trial ends skips nothing.

The parts: ui.station.context.StationContext (what screens read), ui.station.order
(which trial is next, reruns), ui.station.running.RunningTrial (one trial from
countdown to finish), ui.station.actions (the transitions, a table of bound methods),
ui.station.pages (between-trial screens), the trial's own screen (ui.screens),
ui.screens.questionnaire and ui.io_thread (every disk write off the frame loop). Time
and events are injectable (``clock``, ``script``): tests and screenshots run the real
code under ``SDL_VIDEODRIVER=dummy`` without waiting.
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import pygame

from shiphandling.experiments.lifecycle import TrialLifecycle

from ..drawing.instruments import COLORS, set_min_text
from ..input.devices import open_joystick
from ..io_thread import IOThread
from ..sound import Sounds
from ..widgets import font_sizes
from ..window import open_window
from .actions import StationActions
from .context import StationContext
from .focus import FocusWatch
from .loop import run_frames
from .pages import PAGES, draw_overlay
from .states import COUNTDOWN_S, GUARDED, IN_TRIAL, INPUT_GUARD_S, OVERLAYS, State

__all__ = ["Station"]


class Station(StationActions):
    """One session of one participant at the helm station.

    ``study``: an experiments.protocol.Study; ``out_dir``: its folder; ``participant``:
    None asks for it on screen; ``size``/``fullscreen``/``display``: the window;
    ``device``: the joystick index (None: the protocol's device per trial); ``clock``:
    monotonic seconds; ``script(frame, station)``: called every frame before events are
    read (tests post events there); ``fps``: frame pacing (None: as fast as possible);
    ``dp_axes``: joystick axes of the DP command (X, Y, N); ``rerun_changed``: rerun
    complete trials recorded from another spec (``--rerun-changed``); ``nmea``: the
    NMEA output's settings (None: the protocol's).
    """

    def __init__(self, study, out_dir: Path, participant: str | None = None,
                 size=(1280, 800), fullscreen: bool = False, device: int | None = None,
                 clock=time.monotonic, script=None, fps: float | None = 60.0,
                 calibration_path: Path | None = None, dp_axes=None,
                 rerun_changed: bool = False, display: int = 0, nmea=None,
                 focus_probe=None, window_probe=None):
        self.study, self.settings, self.out_dir = study, study.station, Path(out_dir)
        self.clock, self.script, self.fps = clock, script, fps
        self.io = IOThread()
        self.screen, self.window_note = open_window(size, fullscreen, display,
                                                    f"Helm station - {study.name}",
                                                    **({"probe": window_probe}
                                                       if window_probe else {}))
        if self.window_note:
            print(self.window_note, file=sys.stderr)
        pygame.font.init()
        pygame.joystick.init()
        self.nmea = nmea if nmea is not None else self.settings.nmea_settings()
        self.sounds = Sounds(self.settings)
        self.context = StationContext(
            study, self.settings, TrialLifecycle(self.out_dir, rerun_changed=rerun_changed),
            self.sounds, lambda index: self.open_joystick(index), device, calibration_path,
            tuple(dp_axes) if dp_axes is not None else None)
        self.life = self.context.life
        self.focus = FocusWatch(focus_probe)
        self.state, self.entered, self.returns_to = State.PARTICIPANT, -math.inf, State.PARTICIPANT
        self.trial = None         # the RunningTrial (ui.station.running)
        self.flow = None          # a questionnaire or the participant form
        self.rerun_meta: dict = {}
        self.beeps = 0
        self.frame = 0
        self.frame_times: list[float] = []
        self.errors: list[str] = []
        self.running = True
        self.pacer = pygame.time.Clock()
        self.keys = self.transitions()
        self.now = self.clock()
        self.go(State.PARTICIPANT)
        if participant is not None:
            self.set_participant(participant)

    # ------------------------------------------------------------ what tests read
    specs = property(lambda self: self.context.specs)
    participant = property(lambda self: self.context.participant)
    results = property(lambda self: self.context.results)
    spec = property(lambda self: self.context.spec)

    @property
    def session(self):
        """The open trial's session (None between trials)."""
        t = self.trial
        return t.session if t is not None and not t.done else None

    helm = property(lambda self: self.trial.helm if self.trial else None)
    fsclock = property(lambda self: self.trial.fsclock if self.trial else None)

    def open_joystick(self, index: int | None):
        """The joystick a trial asked for (tests replace this with a fake)."""
        return open_joystick(index)

    # ------------------------------------------------------------ state, time
    def tick(self) -> float:
        """Read the clock once for this frame: everything in the frame uses ``now``."""
        self.now = self.clock()
        return self.now

    def go(self, state: State) -> None:
        self.state, self.entered = state, self.now

    @property
    def accepts_keys(self) -> bool:
        """False in the first INPUT_GUARD_S of a between-trial screen."""
        return not (self.state in GUARDED and self.now - self.entered < INPUT_GUARD_S)

    def log_event(self, token: str) -> None:
        if self.session is not None:
            self.trial.event(token, self.now)

    # ------------------------------------------------------------ events
    def drain_helm(self) -> None:
        if self.helm is None or self.session is None:
            return
        for token in self.helm.take_events():
            self.log_event(token)
            if token == "device_lost" and self.state == State.RUNNING:
                self.pause("device_lost", State.DEVICE_LOST, log_reason=False)
            elif token == "device_restored":
                self.context.message = "input device reconnected: press SPACE to continue"

    def check_focus(self) -> None:
        """A running trial without the keyboard pauses (``focus_lost``)."""
        if self.state == State.RUNNING and self.session is not None and not self.focus.focused:
            self.pause("focus_lost")

    def handle(self, ev) -> None:
        self.focus.note(ev)
        if ev.type == pygame.QUIT:
            if self.session is not None:
                self.log_event("window_closed")
                self.finish_trial("aborted")
            self.running = False
            return
        if self.session is not None and self.state in IN_TRIAL:
            self.trial.view.handle_event(ev, self.screen.get_size())
            self.drain_helm()
            if ev.type == pygame.WINDOWFOCUSLOST and self.state == State.RUNNING:
                self.pause("focus_lost")
        if ev.type not in (pygame.KEYDOWN, pygame.MOUSEBUTTONDOWN) or not self.accepts_keys:
            return
        if self.state == State.PARTICIPANT:
            if ev.type == pygame.KEYDOWN:
                self.type_key(ev)
        elif self.state in (State.FORM, State.QUESTIONNAIRE):
            if self.flow.handle_event(ev, self.screen.get_size()):
                (self.form_done if self.state == State.FORM else self.questions_done)()
        elif ev.type == pygame.KEYDOWN:
            action = self.keys.get(self.state, {}).get(ev.key)
            if action:
                action()

    # ------------------------------------------------------------ time, drawing
    def update(self, elapsed: float) -> None:
        ctx = self.context
        if self.state == State.COUNTDOWN:
            ctx.countdown -= elapsed
            beeps = int(math.ceil(COUNTDOWN_S - max(ctx.countdown, 0.0) - 1e-9))
            while self.beeps < min(beeps, int(COUNTDOWN_S)):
                self.beeps += 1
                self.sounds.play("countdown")
            if ctx.countdown <= 0 and self.trial.opened():
                self.start_trial()
        elif self.state == State.REST:
            ctx.rest_left = max(0.0, ctx.rest_left - elapsed)
        elif self.state in IN_TRIAL and self.session:
            self.check_focus()
            self.trial.step(elapsed, self.now)
            self.drain_helm()
            self.sounds.hum(self.trial.view.hum_level() if self.state == State.RUNNING else 0.0)
            if self.session.done:
                self.finish_trial("complete")

    def draw(self) -> None:
        s = self.screen
        w, h = s.get_size()
        set_min_text(h)
        if self.state in IN_TRIAL and self.session:
            if not self.trial.view.covers_screen:    # a screen painting every pixel
                s.fill(COLORS["bg"])
            self.draw_trial()
            if self.state in OVERLAYS:
                big, mid, _ = font_sizes(h)
                draw_overlay(s, self.state, self.context.message, self.trial.paused_by,
                             big, mid)
            return
        s.fill(COLORS["bg"])
        if self.state in (State.FORM, State.QUESTIONNAIRE):
            self.flow.draw(s)
        else:
            PAGES[self.state](s, self.context, w, h, *font_sizes(h))

    def draw_trial(self) -> None:
        self.trial.view.draw(self.screen, self.session.view(), self.state != State.RUNNING,
                             self.context.label(self.session.spec))

    # ------------------------------------------------------------ the frame loop
    def run(self, max_frames: int | None = None) -> list[dict]:
        """Run the session until the end screen is closed (or ``max_frames``)."""
        return run_frames(self, max_frames)

    def wait_io(self) -> None:
        """Wait for the I/O thread's pending jobs (screenshots and tests that drive the
        station by hand, without frames, use this)."""
        self.io.drain()

    def close(self) -> None:
        """Wait for the I/O thread (logs finalised and indexed) and stop the sound."""
        self.errors += [str(e) for e in self.io.drain()]
        self.sounds.stop()

    def show(self, state: State) -> None:
        """Put a between-trial screen up as it is (screenshots set the context first)."""
        self.go(state)

    def screenshot(self, path: Path) -> Path:
        self.draw()
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        pygame.image.save(self.screen, str(path))
        return path

