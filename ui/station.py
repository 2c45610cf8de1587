"""The station: trial flow for volunteers and the real-time loop, as a small state
machine (:class:`State`, the key table :data:`KEYS`) around the one trial life cycle
(experiments.lifecycle) that headless runs use too.

The flow is the same for every kind of trial; what is on screen during a trial and
which input is read come from the trial's screen (ui.screens, found through its
kind): the helm-and-compass screen for course keeping, the plan-view DP screen for
dynamic positioning.

Flow (driven by the protocol): participant id -> participant form (optional) ->
instructions -> for each trial: ready (SPACE; the experimenter chooses how to rerun a
trial that was started before and not finished) -> countdown -> trial ->
questionnaires (optional) -> feedback (optional, with the previous trial's for
reference) -> rest -> ... -> end. Keys: SPACE starts/continues, P pauses (simulated
time stops, logged), ESC asks for confirmation and then aborts the trial (log kept,
status aborted), or at a between-trial screen ends the session; R on the ready screen
after a practice trial repeats it. A joystick that disappears pauses the trial; it
continues on SPACE (joystick back) or K (keyboard). Losing the window focus pauses
the trial, checked every frame and not only on the focus event; a focus lost during the
countdown starts the trial paused (``focus_lost``), so no row is logged with a keyboard
that cannot reach the helm. Keys pressed in the first second of a between-trial screen are ignored, so a
key held as a trial ends does not skip the next screen.

Input never silently dies: keyboard, mouse and joystick are all live (the last one
used wins, every switch logged), key releases reach the helm in every trial state,
held keys are forgotten on pause, dialogs and focus loss, and resuming is refused while
the trial's joystick is unplugged. Every event is logged with its simulated time and
its wall-clock time since the trial started; the sidecar gets the pauses and their
total.

Real-time loop: physics runs at the core's fixed dt from an accumulator fed with
wall time (ui.clock.FixedStepClock), decoupled from drawing; every step samples the
helm. Disk I/O never happens on this thread: the log's writer writes and fsyncs from
its own thread, and claiming, opening, finishing and indexing a trial, questionnaire
answers and the participant form go to the station's I/O thread (ui.io_thread).
Late frames, the largest step lag and time drift go into the sidecar.

Time and events are injectable (``clock``, ``script``) so tests and screenshots run
the real code under ``SDL_VIDEODRIVER=dummy`` without waiting.
"""

from __future__ import annotations

import math
import os
import sys
import time
import zlib
from concurrent.futures import wait
from dataclasses import replace
from enum import Enum
from pathlib import Path

import pygame

from shiphandling.experiments import kinds
from shiphandling.experiments.lifecycle import LockBusy, SpecChanged, TrialLifecycle
from shiphandling.experiments.trial_run import TrialRun
from shiphandling.experiments.nmea import attach as attach_nmea
from shiphandling.experiments.participants import (
    previous_station_scores,
    read_participant,
    save_participant,
)
from shiphandling.specs.identity import normalize_participant

from .clock import FixedStepClock
from .drawing.instruments import COLORS, draw_alert_panel, set_min_text, text
from .input.devices import open_joystick
from .io_thread import IOThread
from .screens import screen_for
from .screens.course import layout
from .screens.questionnaire import FormFlow, QuestionnaireFlow
from .sound import Sounds
from .widgets import font_sizes
from .window import DisplayError, check_display, open_window

__all__ = ["Station", "State", "KEYS", "layout", "run_session", "DisplayError", "check_display",
           "INPUT_GUARD_S"]

COUNTDOWN_S = 3.0
INPUT_GUARD_S = 1.0
"""Keys pressed this soon after a between-trial screen appears are ignored."""


class State(Enum):
    PARTICIPANT = "participant"
    FORM = "form"
    INSTRUCTIONS = "instructions"
    READY = "ready"
    RERUN = "rerun"
    COUNTDOWN = "countdown"
    RUNNING = "running"
    PAUSED = "paused"
    CONFIRM_ABORT = "confirm_abort"
    DEVICE_LOST = "device_lost"
    QUESTIONNAIRE = "questionnaire"
    FEEDBACK = "feedback"
    REST = "rest"
    CONFIRM_QUIT = "confirm_quit"
    END = "end"


IN_TRIAL = (State.RUNNING, State.PAUSED, State.CONFIRM_ABORT, State.DEVICE_LOST)
"""States with an open trial session (its screen is drawn, its clock advanced)."""
GUARDED = (State.INSTRUCTIONS, State.READY, State.RERUN, State.FEEDBACK, State.REST,
           State.END, State.QUESTIONNAIRE, State.FORM)
"""Between-trial screens that ignore keys for INPUT_GUARD_S after they appear."""

KEYS = {
    State.INSTRUCTIONS: {pygame.K_SPACE: "_begin", pygame.K_ESCAPE: "_ask_quit",
                         pygame.K_f: "_edit_form"},
    State.READY: {pygame.K_SPACE: "_start_countdown", pygame.K_ESCAPE: "_ask_quit",
                  pygame.K_r: "_repeat_practice"},
    State.RERUN: {pygame.K_s: "_rerun_same", pygame.K_n: "_rerun_new",
                  pygame.K_ESCAPE: "_skip_trial"},
    State.REST: {pygame.K_SPACE: "_rest_done", pygame.K_ESCAPE: "_ask_quit"},
    State.CONFIRM_QUIT: {pygame.K_y: "_end", pygame.K_n: "_back", pygame.K_ESCAPE: "_back"},
    State.RUNNING: {pygame.K_p: "_pause", pygame.K_ESCAPE: "_ask_abort"},
    State.PAUSED: {pygame.K_p: "_resume", pygame.K_SPACE: "_resume"},
    State.CONFIRM_ABORT: {pygame.K_y: "_abort", pygame.K_n: "_resume", pygame.K_ESCAPE: "_resume"},
    State.DEVICE_LOST: {pygame.K_k: "_keyboard_fallback", pygame.K_SPACE: "_resume"},
    State.FEEDBACK: {pygame.K_SPACE: "_after_feedback"},
    State.END: {pygame.K_SPACE: "_close", pygame.K_ESCAPE: "_close", pygame.K_RETURN: "_close"},
}
"""The transition table: in a state, a key calls a Station method (its transition)."""

OVERLAYS = {
    State.PAUSED: ("PAUSED", "press P or SPACE to continue"),
    State.CONFIRM_ABORT: ("Stop this trial?", "Y = stop (what you did so far is kept)   "
                          "N = continue"),
    State.DEVICE_LOST: ("Input device disconnected",
                        "reconnect it and press SPACE, or press K to use the keyboard"),
}


class Station:
    """One session of one participant at the helm station.

    Parameters
    ----------
    study : experiments.protocol.Study
    out_dir : Path
        Study folder for the logs and catalogue.
    participant : str or None
        None asks for it on screen.
    size : (int, int)
        Window size; ``fullscreen`` uses the display's size.
    device : int or None
        Joystick index to use (None: the protocol's device per trial).
    clock : callable
        Monotonic seconds (injectable).
    script : callable(frame, station) or None
        Called every frame before events are read (tests post events here).
    fps : float or None
        Frame pacing (None: as fast as possible, for tests and benchmarks).
    dp_axes : (int, int, int) or None
        Joystick axes for the DP command (X, Y, N); None: ui.input.dp.AXES.
    rerun_changed : bool
        Rerun complete trials recorded from another spec (as ``--rerun-changed``).
    """

    def __init__(self, study, out_dir: Path, participant: str | None = None,
                 size=(1280, 800), fullscreen: bool = False, device: int | None = None,
                 clock=time.monotonic, script=None, fps: float | None = 60.0,
                 calibration_path: Path | None = None, dp_axes=None,
                 rerun_changed: bool = False, display: int = 0, nmea=None,
                 focus_probe=None, window_probe=None):
        self.study = study
        self._focus_events = True            # what WINDOWFOCUSLOST/GAINED last said
        self._focus_probe = focus_probe or _keyboard_focus
        self.settings = study.station
        self.out_dir = Path(out_dir)
        self.life = TrialLifecycle(self.out_dir, rerun_changed=rerun_changed)
        self.io = IOThread()
        self.participant = participant
        self.clock = clock
        self.script = script
        self.fps = fps
        self.device_index = device
        self.calibration_path = calibration_path
        self.dp_axes = tuple(dp_axes) if dp_axes is not None else None
        self.screen, self.window_note = open_window(size, fullscreen, display,
                                                    f"Helm station - {study.name}",
                                                    **({"probe": window_probe}
                                                       if window_probe else {}))
        if self.window_note:
            print(self.window_note, file=sys.stderr)
        pygame.font.init()
        pygame.joystick.init()
        self.nmea = nmea if nmea is not None else self.settings.nmea_settings()
        self._feed = None
        self.sounds = Sounds(self.settings)
        self.state = State.PARTICIPANT
        self._entered = -math.inf
        self._return = self.state
        self.typed = ""
        self.specs: list = []
        self.index = 0
        self.trial_run = None
        self.session = None
        self.view = None          # the running trial's screen (ui.screens)
        self.helm = None
        self.flow = None          # a questionnaire or the participant form
        self.fsclock: FixedStepClock | None = None
        self._opening = None
        self.countdown = 0.0
        self.rest_left = 0.0
        self.message = ""
        self.last_feedback = None
        self.previous_feedback: dict[str, float] = {}
        self.frame = 0
        self.frame_times: list[float] = []
        self.results: list[dict] = []
        self.errors: list[str] = []
        self.running = True
        self._sq_err = [0.0, 0]
        self._max_lag = 0.0
        self._trial_t0 = 0.0
        self._pause_start: tuple[float, float, str] | None = None
        self._pauses: list[dict] = []
        self._last_finished = None
        self._pacer = pygame.time.Clock()
        self.now = self.clock()
        self._go(State.PARTICIPANT)
        if participant is not None:
            self._set_participant(participant)

    # ------------------------------------------------------------ state, time
    def tick(self) -> float:
        """Read the clock once for this frame: everything in the frame uses ``now``."""
        self.now = self.clock()
        return self.now

    def _go(self, state: State) -> None:
        self.state = state
        self._entered = self.now

    def _wall(self) -> float:
        """Wall-clock seconds since the running trial started (pauses included)."""
        return self.now - self._trial_t0

    def _event(self, token: str) -> None:
        if self.session is not None:
            self.session.event(token, wall_s=self._wall())

    @property
    def spec(self):
        return self.specs[self.index] if self.index < len(self.specs) else None

    def open_joystick(self, index: int | None):
        """The joystick a trial asked for (tests replace this with a fake)."""
        return open_joystick(index)

    # ----------------------------------------------------------- participant
    def _set_participant(self, pid: str) -> None:
        pid = normalize_participant(pid)          # one person, however the id was typed
        self.participant = pid
        self.specs = self.study.trials_for(pid)
        self.previous_feedback = {kind: score["value"] for kind, score in
                                  previous_station_scores(map(self.life.folder,
                                                              self.specs)).items()}
        stored = read_participant(self.out_dir, pid) if self.settings.participant_form else None
        self._form_on_file = None if stored is None else str(stored.get("saved_utc", ""))[:10]
        if self.settings.participant_form and stored is None:
            self._open_form()
        else:                 # asked once per participant: a restart keeps the answers
            self._go(State.INSTRUCTIONS)

    def _open_form(self) -> None:
        self.flow = FormFlow(self.settings.participant_form)
        self._go(State.FORM)

    def _edit_form(self) -> None:
        """F at the instructions: the experimenter asks the form again on purpose; the
        answers become a new version (experiments.participants keeps the earlier ones)."""
        if self.settings.participant_form:
            self._open_form()

    def _form_done(self) -> None:
        self.io.submit(save_participant, self.out_dir, self.participant, self.flow.answers)
        self.flow = None
        self._go(State.INSTRUCTIONS)

    # ------------------------------------------------------------------ trials
    _SKIPPED = {"changed": "was recorded earlier from another spec: skipped (restart with "
                           "--rerun-changed to run it again)",
                "busy": "is being recorded by another process: skipped"}

    def _label(self, spec=None) -> str:
        """What the volunteer reads for a trial: no internal names."""
        spec = spec or self.spec
        if spec.practice:
            return "Practice trial"
        main = [s for s in self.specs if not s.practice]
        return f"Trial {main.index(spec) + 1} of {len(main)}" if spec in main else "Trial"

    def _skip_complete(self) -> None:
        """Move past trials that are complete already (or cannot be run here: their log
        was made from another spec, or another process is writing them; said on the
        ready screen)."""
        while self.spec is not None:
            state = self.life.peek(self.spec)
            if state in ("run", "rerun"):
                return
            if state in self._SKIPPED:
                self.message = f"{self._label()} {self._SKIPPED[state]}"
            self.index += 1

    def _next_screen(self) -> None:
        """READY for the next trial, the experimenter's RERUN choice first when it was
        started before, or END."""
        self._skip_complete()
        if self.spec is None:
            self._go(State.END)
        elif self.life.peek(self.spec) == "rerun":
            self._go(State.RERUN)
        else:
            self._go(State.READY)

    def _open_job(self, spec, helm, helm_info, extra):
        """I/O thread: claim and open a trial (or say why not): its TrialRun
        (experiments.trial_run) and the opened session, None when it is complete already
        (LockBusy when another process writes it)."""
        run = TrialRun(self.life, spec)
        if run.claim(raise_busy=True) is not None:        # complete already
            return run, None
        session = run.open(helm, helm_info=helm_info, extra_meta=extra, background=True,
                           index=False)
        self.io.submit(run.index_running)    # after this job, before finish
        return run, session

    def _start_countdown(self) -> None:
        spec = self.spec
        self.view = screen_for(spec)(self, spec)
        self.helm = self.view.helm
        extra = {"interface": self.view.interface, **getattr(self, "_rerun_meta", {})}
        self._rerun_meta = {}
        self._opening = self.io.submit(self._open_job, spec, self.helm, self.view.helm_info(),
                                       extra)
        self.countdown = COUNTDOWN_S
        self._beeps = 0
        self._go(State.COUNTDOWN)

    def _opening_ready(self) -> bool:
        """Whether the I/O thread has opened the trial; waits at most 50 ms for it (the
        frame loop goes on drawing "preparing" while a slow disk keeps it longer, and the
        wait hands the interpreter to the I/O thread, which an unpaced loop would starve)."""
        wait([self._opening], timeout=0.05)
        return self._opening.done()

    def start_trial(self) -> None:
        """The countdown is over: run the trial the I/O thread opened."""
        try:
            self.trial_run, self.session = self._opening.result()
        except (LockBusy, SpecChanged) as exc:
            self.message = str(exc)
            self.index += 1
            self._next_screen()
            return
        if self.session is None:                 # complete already
            self.index += 1
            self._next_screen()
            return
        self.view.on_open(self.session)
        self._feed = attach_nmea(self.session, kinds.nmea_feed(self.spec, self.session.columns,
                                                             self.nmea))
        self.fsclock = FixedStepClock(self.spec.dt, target_fps=self.fps or 60.0)
        self._sq_err = [0.0, 0]
        self._max_lag = 0.0
        self._pauses = []
        self._pause_start = None
        self._trial_t0 = self.now
        self.session.mark_started()          # start_utc: wall_s = 0 is this frame
        self.sounds.play("start")
        self._go(State.RUNNING)
        self._check_focus()       # the focus went during the countdown: start paused

    def finish_trial(self, status: str) -> None:
        stats = self.fsclock.stats()
        stats["max_step_lag_s"] = self._max_lag
        if self._pause_start is not None:
            self._end_pause()
        pause_total = sum(p["duration_s"] for p in self._pauses)
        spec, session, run = self.spec, self.session, self.trial_run
        rms = math.sqrt(self._sq_err[0] / self._sq_err[1]) if self._sq_err[1] else float("nan")
        shown = {"name": kinds.kind_of(spec).score_name,
                 "value": rms if math.isfinite(rms) else None}
        future = self.io.submit(run.finish, status, realtime=stats,
                                pauses=list(self._pauses), pause_total_s=pause_total,
                                station_score=shown)
        self.last_feedback = rms
        self.results.append({"trial": spec.trial, "kind": spec.kind, "status": status,
                             kinds.kind_of(spec).score_name: rms,
                             "score_label": self.view.result_label.format(rms),
                             "path": str(session.folder), "pause_total_s": pause_total,
                             **stats})
        if self._feed is not None:
            self._feed.close()
            self.results[-1]["nmea"] = self._feed.report()
            self._feed = None
        self.sounds.hum(0.0)
        self.sounds.play("end")
        self.session = None
        self._finished = (spec, session.folder, future, status)
        self._last_finished = spec if status == "complete" else None
        self.index += 1
        asked = self.study.questionnaires_for(spec)
        if status == "complete" and asked:
            self.flow = QuestionnaireFlow(asked, self.settings.tlx_pairwise,
                                          kinds.kind_of(spec).subject)
            self._go(State.QUESTIONNAIRE)
        else:
            self._after_questions()

    def _questions_done(self) -> None:
        spec, folder, _, _ = self._finished
        record = self.flow.record()
        self.io.submit(self.life.amend, folder, questionnaires=record)
        self.results[-1]["questionnaires"] = record
        self.flow = None
        self._after_questions()

    def _after_questions(self) -> None:
        spec, _, _, status = self._finished
        if status == "complete" and spec.feedback:
            self._go(State.FEEDBACK)
        else:
            self._after_trial(spec)

    def _after_trial(self, spec) -> None:
        self.previous_feedback[spec.kind] = self.last_feedback
        self._skip_complete()
        if self.spec is None:
            self._go(State.END)
        elif spec.rest_s > 0:
            self.rest_left = spec.rest_s
            self._go(State.REST)
        else:
            self._next_screen()

    # ------------------------------------------------------------ transitions
    def _begin(self) -> None:
        self._next_screen()

    def _ask_quit(self) -> None:
        self._return = self.state
        self._go(State.CONFIRM_QUIT)

    def _end(self) -> None:
        self._go(State.END)

    def _back(self) -> None:
        self._go(self._return)

    def _pause(self, reason: str = "pause", state: State = State.PAUSED,
               log_reason: bool = True) -> None:
        self.helm.release_all()
        self.fsclock.pause()
        if reason != "pause" and log_reason:
            self._event(reason)
        self._event("pause")
        if self._pause_start is None:
            self._pause_start = (self.session.k * self.spec.dt, self._wall(), reason)
        self._go(state)

    def _ask_abort(self) -> None:
        self._pause("abort_dialog", State.CONFIRM_ABORT)

    def _abort(self) -> None:
        self._event("abort")
        self.finish_trial("aborted")

    def _end_pause(self) -> None:
        t, w, reason = self._pause_start
        self._pauses.append({"t_s": t, "wall_s": w, "duration_s": self._wall() - w,
                             "reason": reason})
        self._pause_start = None

    def _resume(self) -> None:
        """Continue the trial, unless its device is unplugged (then: DEVICE_LOST)."""
        if not self.helm.connected:
            self.message = ""
            self._go(State.DEVICE_LOST)
            return
        self._event("resume")
        self._end_pause()
        self.helm.release_all()
        self.helm.hold_pressed(pygame.key.get_pressed())   # a key held through the pause
        self.fsclock.resume()
        self._go(State.RUNNING)
        self.message = ""

    def _keyboard_fallback(self) -> None:
        self.helm.use_keyboard()
        self._drain_helm()
        self._event("keyboard_fallback")
        self._resume()

    def _after_feedback(self) -> None:
        self._after_trial(self._finished[0])

    def _rest_done(self) -> None:
        if self.rest_left <= 0:
            self._next_screen()

    def _close(self) -> None:
        self.running = False

    def _repeat_practice(self) -> None:
        """R on the ready screen after a practice trial: do it once more (a trial of its
        own, ``NAME-repeatN``, same disturbance)."""
        done = self._last_finished
        if done is None or not done.practice:
            return
        n = sum(1 for s in self.specs if s.trial.startswith(done.trial.split("-repeat")[0]
                                                            + "-repeat")) + 1
        base = done.trial.split("-repeat")[0]
        self.specs.insert(self.index, replace(done, trial=f"{base}-repeat{n}"))
        self._last_finished = None
        self.message = "the practice trial will be repeated"
        self._go(State.READY)

    def _rerun(self, new_seed: bool) -> None:
        spec = self.spec
        prev = self.life.previous(spec) or {}
        meta = {"rerun": {"previous_status": prev.get("status", "unknown"),
                          "previous_samples": prev.get("n_samples"),
                          "disturbance": "new" if new_seed else "same",
                          "previous_seed": spec.seed}}
        if new_seed:
            seed = zlib.crc32(f"{spec.seed}/rerun/{prev.get('start_utc', '')}".encode())
            self.specs[self.index] = replace(spec, seed=seed)
            meta["rerun"]["seed"] = seed
        self._rerun_meta = meta
        self._go(State.READY)

    def _rerun_same(self) -> None:
        self._rerun(False)

    def _rerun_new(self) -> None:
        self._rerun(True)

    def _skip_trial(self) -> None:
        self.message = f"{self._label()} skipped by the experimenter"
        self.index += 1
        self._next_screen()

    # ------------------------------------------------------------------ events
    def _drain_helm(self) -> None:
        if self.helm is None or self.session is None:
            return
        for token in self.helm.take_events():
            self._event(token)
            if token == "device_lost" and self.state == State.RUNNING:
                self._pause("device_lost", State.DEVICE_LOST, log_reason=False)
            elif token == "device_restored":
                self.message = "input device reconnected: press SPACE to continue"

    @property
    def focused(self) -> bool:
        """Whether the window has the keyboard: the last focus event and, every frame, the
        window system's own answer (a focus lost while no event reached us counts)."""
        return self._focus_events and self._focus_probe()

    def _check_focus(self) -> None:
        """A running trial without the keyboard pauses (``focus_lost``), in whatever way
        the focus went; checked every frame, not only on the event."""
        if self.state == State.RUNNING and self.session is not None and not self.focused:
            self._pause("focus_lost")

    def handle(self, ev) -> None:
        if ev.type in (pygame.WINDOWFOCUSLOST, pygame.WINDOWFOCUSGAINED):
            self._focus_events = ev.type == pygame.WINDOWFOCUSGAINED
        elif ev.type == pygame.KEYDOWN:          # a key that reached us: we have the focus
            self._focus_events = True
        if ev.type == pygame.QUIT:
            if self.session is not None:
                self._event("window_closed")
                self.finish_trial("aborted")
            self.running = False
            return
        if self.view is not None and self.session is not None and self.state in IN_TRIAL:
            self.view.handle_event(ev, self.screen.get_size())
            self._drain_helm()
            if ev.type == pygame.WINDOWFOCUSLOST and self.state == State.RUNNING:
                self._pause("focus_lost")
        if ev.type not in (pygame.KEYDOWN, pygame.MOUSEBUTTONDOWN):
            return
        if self.state in GUARDED and self.now - self._entered < INPUT_GUARD_S:
            return
        if self.state == State.PARTICIPANT:
            if ev.type == pygame.KEYDOWN:
                self._type(ev)
            return
        if self.state in (State.FORM, State.QUESTIONNAIRE):
            if self.flow.handle_event(ev, self.screen.get_size()):
                (self._form_done if self.state == State.FORM else self._questions_done)()
            return
        if ev.type != pygame.KEYDOWN:
            return
        action = KEYS.get(self.state, {}).get(ev.key)
        if action:
            getattr(self, action)()

    def _type(self, ev) -> None:
        if ev.key in (pygame.K_RETURN, pygame.K_KP_ENTER) and self.typed.strip():
            try:
                self._set_participant(self.typed.strip())
            except ValueError as exc:
                self.message = str(exc)
        elif ev.key == pygame.K_BACKSPACE:
            self.typed = self.typed[:-1]
        elif ev.unicode and (ev.unicode.isalnum() or ev.unicode in "-_") and len(self.typed) < 32:
            self.typed += ev.unicode

    # -------------------------------------------------------------------- time
    def update(self, elapsed: float) -> None:
        if self.state == State.COUNTDOWN:
            self.countdown -= elapsed
            beeps = int(math.ceil(COUNTDOWN_S - max(self.countdown, 0.0) - 1e-9))
            while self._beeps < min(beeps, int(COUNTDOWN_S)):
                self._beeps += 1
                self.sounds.play("countdown")
            if self.countdown <= 0 and self._opening_ready():
                self.start_trial()
        elif self.state == State.REST:
            self.rest_left = max(0.0, self.rest_left - elapsed)
        elif self.state in IN_TRIAL and self.session:
            self._check_focus()
            self._step_trial(elapsed)

    def _step_trial(self, elapsed: float) -> None:
        n = self.fsclock.advance(elapsed)
        spec = self.session.spec
        kind = kinds.kind_of(spec)
        for _ in range(n):
            if self.session.done:
                break
            lag = self.fsclock.wall - self.session.k * spec.dt
            self._max_lag = max(self._max_lag, lag)
            obs = self.session.step(wall_s=self._wall())     # the events' clock
            if obs.t >= spec.run_in_s:
                self._sq_err[0] += kind.error_sample(obs) ** 2
                self._sq_err[1] += 1
            for token in self.view.after_step(obs):
                self._event(token)
        self._drain_helm()
        self.sounds.hum(self.view.hum_level() if self.state == State.RUNNING else 0.0)
        if self.session.done:
            self.finish_trial("complete")

    # -------------------------------------------------------------------- draw
    def draw(self) -> None:
        s = self.screen
        w, h = s.get_size()
        set_min_text(h)
        if self.state in IN_TRIAL and self.session:
            if not self.view.covers_screen:    # a screen that paints every pixel needs no clear
                s.fill(COLORS["bg"])
            self._draw_trial_and_overlay()
            return
        s.fill(COLORS["bg"])
        if self.state in (State.FORM, State.QUESTIONNAIRE):
            self.flow.draw(s)
            return
        getattr(self, f"_draw_{self.state.value}")(s, w, h, *font_sizes(h))

    def draw_trial(self) -> None:
        self.view.draw(self.screen, self.session.view(), self.state != State.RUNNING,
                       self._label(self.session.spec))

    def _draw_trial_and_overlay(self) -> None:
        s = self.screen
        w, h = s.get_size()
        big, mid, _ = font_sizes(h)
        self.draw_trial()
        if self.state in OVERLAYS:
            shade = pygame.Surface((w, h), pygame.SRCALPHA)
            shade.fill((0, 0, 0, 150))
            s.blit(shade, (0, 0))
            title, line = OVERLAYS[self.state]
            if self.state == State.PAUSED and self._pause_start and \
                    self._pause_start[2] == "focus_lost":
                title = "PAUSED: the window lost focus"
            # solid: no dial shows through the text
            draw_alert_panel(s, alert_panel(w, h), title, self.message or line, big, mid)

    def _draw_participant(self, s, w, h, big, mid, small) -> None:
        text(s, "Participant ID", (w / 2, h * 0.3), big, bold=True)
        box = pygame.Rect(0, 0, w * 0.4, big * 1.4)
        box.center = (w / 2, h * 0.45)
        pygame.draw.rect(s, COLORS["panel"], box, border_radius=6)
        text(s, self.typed + "_", box.center, mid)
        text(s, self.message or "the experimenter types the id and presses ENTER",
             (w / 2, h * 0.58), small, COLORS["dim"])

    def _draw_instructions(self, s, w, h, big, mid, small) -> None:
        text(s, self.study.description or "Welcome", (w / 2, h * 0.12), mid, bold=True)
        for k, line in enumerate((self.study.instructions or "").splitlines()):
            text(s, line, (w / 2, h * 0.25 + k * small * 1.5), small)
        n = len([x for x in self.specs if not x.practice])
        practice = len(self.specs) - n
        text(s, f"{n} trial{'s' if n != 1 else ''}"
             + (f" after {practice} practice trial{'s' if practice != 1 else ''}"
                if practice else ""),
             (w / 2, h * 0.75), small, COLORS["dim"])
        text(s, "press SPACE to begin", (w / 2, h * 0.85), mid, COLORS["lubber"], bold=True)
        if getattr(self, "_form_on_file", None) is not None:
            text(s, f"participant form answered on {self._form_on_file}: kept "
                 "(experimenter: F to ask it again)", (w / 2, h * 0.93), small, COLORS["dim"])

    def _draw_ready(self, s, w, h, big, mid, small) -> None:
        spec = self.spec
        text(s, self._label(), (w / 2, h * 0.3), big, bold=True)
        text(s, _duration_words(spec.duration_s), (w / 2, h * 0.42), mid)
        if self.message:
            text(s, self.message, (w / 2, h * 0.55), small, COLORS["alert"])
        text(s, "press SPACE to start", (w / 2, h * 0.72), mid, COLORS["lubber"], bold=True)
        if self._last_finished is not None and self._last_finished.practice:
            text(s, "R: do the practice trial once more", (w / 2, h * 0.82), small, COLORS["dim"])

    def _draw_rerun(self, s, w, h, big, mid, small) -> None:
        prev = self.life.previous(self.spec) or {}
        status = {"aborted": "stopped", "incomplete": "interrupted"}.get(prev.get("status"),
                                                                           "not finished")
        done = prev.get("n_samples")
        took = f" after {done * self.spec.dt / 60:.1f} min" if isinstance(done, int) else ""
        text(s, "For the experimenter", (w / 2, h * 0.2), big, COLORS["alert"], bold=True)
        text(s, f"{self._label()} was started before and {status}{took}.", (w / 2, h * 0.36), mid)
        text(s, "S = run it again with the same disturbance", (w / 2, h * 0.5), small)
        text(s, "N = run it again with a new disturbance (its seed is logged)", (w / 2, h * 0.58),
             small)
        text(s, "ESC = skip it", (w / 2, h * 0.66), small)
        text(s, "the earlier attempt is kept", (w / 2, h * 0.8), small, COLORS["dim"])

    def _draw_countdown(self, s, w, h, big, mid, small) -> None:
        if self.countdown <= 0:
            text(s, "preparing the trial ...", (w / 2, h / 2), mid)
            return
        text(s, f"{max(1, math.ceil(self.countdown))}", (w / 2, h / 2), int(h * 0.3), bold=True)
        text(s, self.view.countdown_hint if self.view else "", (w / 2, h * 0.8), mid)

    def _draw_feedback(self, s, w, h, big, mid, small) -> None:
        text(s, "Trial finished", (w / 2, h * 0.3), big, bold=True)
        label = (self.view.feedback_label if self.view else "{:.2f}").format(self.last_feedback)
        text(s, label, (w / 2, h * 0.45), mid, COLORS["lubber"])
        prev = self.previous_feedback.get(self._finished[0].kind)
        if prev is not None and math.isfinite(prev):
            shown = (self.view.score_format if self.view else "{:.2f}").format(prev)
            text(s, f"(your previous trial: {shown})",
                 (w / 2, h * 0.53), small, COLORS["dim"])
        text(s, "press SPACE to continue", (w / 2, h * 0.75), mid)

    def _draw_rest(self, s, w, h, big, mid, small) -> None:
        text(s, "Take a rest", (w / 2, h * 0.3), big, bold=True)
        text(s, f"next: {self._label()}", (w / 2, h * 0.45), mid)
        msg = (f"{self.rest_left:.0f} s" if self.rest_left > 0 else "press SPACE when ready")
        text(s, msg, (w / 2, h * 0.6), mid, COLORS["lubber"])

    def _draw_confirm_quit(self, s, w, h, big, mid, small) -> None:
        text(s, "End the session?", (w / 2, h * 0.3), big, COLORS["alert"], bold=True)
        text(s, "Y = end (finished trials are saved)   N = go back", (w / 2, h * 0.5), mid)

    def _draw_end(self, s, w, h, big, mid, small) -> None:
        text(s, "Thank you!", (w / 2, h * 0.3), big, bold=True)
        done = sum(r["status"] == "complete" for r in self.results)
        text(s, f"You completed {done} trial(s).", (w / 2, h * 0.45), mid)
        text(s, "press SPACE to close", (w / 2, h * 0.75), mid, COLORS["dim"])

    # -------------------------------------------------------------------- loop
    def run(self, max_frames: int | None = None) -> list[dict]:
        """Run the session until the end screen is closed (or ``max_frames``)."""
        last = self.tick()
        try:
            while self.running and (max_frames is None or self.frame < max_frames):
                now = self.tick()
                elapsed, last = now - last, now
                if self.script is not None:
                    self.script(self.frame, self)
                for ev in pygame.event.get():
                    self.handle(ev)
                self.update(elapsed)
                t0 = time.perf_counter()
                self.draw()
                pygame.display.flip()
                self.frame_times.append(time.perf_counter() - t0)
                self.frame += 1
                if self.fps:
                    self._pacer.tick(self.fps)
            if self.session is not None:
                self._event("session_closed")
                self.finish_trial("aborted")
        finally:
            self.close()
        return self.results

    def wait_io(self) -> None:
        """Wait for the I/O thread's pending jobs (screenshots and tests that drive the
        station by hand, without frames, use this)."""
        self.io.drain()

    def close(self) -> None:
        """Wait for the I/O thread (logs finalised and indexed) and stop the sound."""
        self.errors += [str(e) for e in self.io.drain()]
        self.sounds.stop()

    def screenshot(self, path: Path) -> Path:
        self.draw()
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        pygame.image.save(self.screen, str(path))
        return path


def _duration_words(seconds: float) -> str:
    """How long a trial is, as a volunteer reads it: "about 40 seconds", "about 1 minute",
    "about 10 minutes"."""
    if seconds < 90:
        return f"about {max(10, int(round(seconds / 10.0)) * 10)} seconds"
    minutes = int(round(seconds / 60.0))
    return f"about {minutes} minute{'s' if minutes != 1 else ''}"


def alert_panel(w: int, h: int) -> pygame.Rect:
    """The fixed alert area of a modal dialog over a trial (the OpenBridge convention of
    one place for alerts): a solid panel across the middle of the screen."""
    panel = pygame.Rect(0, 0, int(w * 0.8), int(h * 0.22))
    panel.center = (w // 2, int(h * 0.47))
    return panel


def _keyboard_focus() -> bool:
    """The window system's answer, where there is one (a dummy or offscreen driver has
    no window to focus: there, only focus events count)."""
    if os.environ.get("SDL_VIDEODRIVER", "") in ("dummy", "offscreen"):
        return True
    return bool(pygame.key.get_focused())


def run_session(study, out_dir: Path, participant: str | None = None, size=(1280, 800),
                fullscreen: bool = False, device: int | None = None, calibrate: bool = False,
                dp_axes=None, rerun_changed: bool = False, display: int = 0,
                nmea=None) -> list[dict]:
    """Open the station window, calibrate the joystick first if asked, run one
    participant's session and close the window; returns the per-trial results."""
    from .input.calibration import calibrate as calibration_screen

    station = Station(study, out_dir, participant=participant, size=size, dp_axes=dp_axes,
                      fullscreen=fullscreen, device=device, rerun_changed=rerun_changed,
                      display=display, nmea=nmea)
    try:
        if calibrate:
            joy = open_joystick(device)
            if joy is None:
                raise ValueError("--calibrate: no joystick connected")
            calibration_screen(joy)
        return station.run()
    finally:
        pygame.quit()
