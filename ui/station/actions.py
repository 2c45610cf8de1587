"""The station's transitions: what a key does in a state (:meth:`StationActions.transitions`,
a table of bound methods), and the steps of a trial at the station (countdown, start,
pause, resume, finish, questionnaires, feedback, rest). Mixed into ui.station.Station,
whose state (``state``, ``context``, ``trial``, ``flow``) they change."""

from __future__ import annotations

import pygame

from shiphandling.experiments import kinds
from shiphandling.experiments.lifecycle import LockBusy, SpecChanged
from shiphandling.experiments.participants import (
    previous_station_scores,
    read_participant,
    save_participant,
)
from shiphandling.specs.identity import normalize_participant

from ..screens import screen_for
from ..screens.questionnaire import FormFlow, QuestionnaireFlow
from . import order
from .context import FinishedTrial
from .running import RunningTrial
from .states import COUNTDOWN_S, State

__all__ = ["StationActions"]


class StationActions:
    """Transitions of the station's state machine (see ui.station.station)."""

    def transitions(self) -> dict:
        """In a state, the bound method a key calls."""
        K = pygame
        return {
            State.INSTRUCTIONS: {K.K_SPACE: self.next_screen, K.K_ESCAPE: self.ask_quit,
                                 K.K_f: self.edit_form},
            State.READY: {K.K_SPACE: self.start_countdown, K.K_ESCAPE: self.ask_quit,
                          K.K_r: self.repeat_practice},
            State.RERUN: {K.K_s: lambda: self.rerun(False), K.K_n: lambda: self.rerun(True),
                          K.K_ESCAPE: self.skip_trial},
            State.REST: {K.K_SPACE: self.rest_done, K.K_ESCAPE: self.ask_quit},
            State.CONFIRM_QUIT: {K.K_y: lambda: self.go(State.END), K.K_n: self.back,
                                 K.K_ESCAPE: self.back},
            State.RUNNING: {K.K_p: self.pause, K.K_ESCAPE: self.ask_abort},
            State.PAUSED: {K.K_p: self.resume, K.K_SPACE: self.resume},
            State.CONFIRM_ABORT: {K.K_y: self.abort, K.K_n: self.resume,
                                  K.K_ESCAPE: self.resume},
            State.DEVICE_LOST: {K.K_k: self.keyboard_fallback, K.K_SPACE: self.resume},
            State.FEEDBACK: {K.K_SPACE: lambda: self.after_trial(self.context.finished.spec)},
            State.END: {K.K_SPACE: self.close_window, K.K_ESCAPE: self.close_window,
                        K.K_RETURN: self.close_window},
        }

    # ------------------------------------------------------------ between trials
    def set_participant(self, pid: str) -> None:
        ctx = self.context
        pid = normalize_participant(pid)          # one person, however the id was typed
        ctx.participant, ctx.specs = pid, self.study.trials_for(pid)
        ctx.previous_feedback = {kind: score["value"] for kind, score in
                                 previous_station_scores(map(self.life.folder,
                                                             ctx.specs)).items()}
        stored = read_participant(self.out_dir, pid) if self.settings.participant_form else None
        ctx.form_on_file = None if stored is None else str(stored.get("saved_utc", ""))[:10]
        if self.settings.participant_form and stored is None:
            self.open_form()
        else:                 # asked once per participant: a restart keeps the answers
            self.go(State.INSTRUCTIONS)

    def open_form(self) -> None:
        self.flow = FormFlow(self.settings.participant_form)
        self.go(State.FORM)

    def next_screen(self) -> None:
        self.go(order.next_state(self.context))

    def type_key(self, ev) -> None:
        """A key on the participant-id screen."""
        ctx = self.context
        if ev.key in (pygame.K_RETURN, pygame.K_KP_ENTER) and ctx.typed.strip():
            try:
                self.set_participant(ctx.typed.strip())
            except ValueError as exc:
                ctx.message = str(exc)
        elif ev.key == pygame.K_BACKSPACE:
            ctx.typed = ctx.typed[:-1]
        elif ev.unicode and (ev.unicode.isalnum() or ev.unicode in "-_") and len(ctx.typed) < 32:
            ctx.typed += ev.unicode

    def edit_form(self) -> None:
        """F at the instructions: the experimenter asks the form again on purpose; the
        answers become a new version (experiments.participants keeps the earlier ones)."""
        if self.settings.participant_form:
            self.open_form()

    def form_done(self) -> None:
        self.io.submit(save_participant, self.out_dir, self.context.participant,
                       self.flow.answers)
        self.flow = None
        self.go(State.INSTRUCTIONS)

    def ask_quit(self) -> None:
        self.returns_to = self.state
        self.go(State.CONFIRM_QUIT)

    def back(self) -> None:
        self.go(self.returns_to)

    def repeat_practice(self) -> None:
        if order.repeat_practice(self.context):
            self.go(State.READY)

    def rerun(self, new_seed: bool) -> None:
        self.rerun_meta = order.choose_rerun(self.context, new_seed)
        self.go(State.READY)

    def skip_trial(self) -> None:
        order.skip_trial(self.context)
        self.next_screen()

    def rest_done(self) -> None:
        if self.context.rest_left <= 0:
            self.next_screen()

    def close_window(self) -> None:
        self.running = False

    # ------------------------------------------------------------ a trial
    def start_countdown(self) -> None:
        spec = self.context.spec
        view = self.context.view = screen_for(spec)(self.context, spec)
        self.trial = RunningTrial(self.io, self.life, spec, view, self.rerun_meta, self.nmea,
                                  self.fps)
        self.rerun_meta = {}
        self.context.countdown = COUNTDOWN_S
        self.beeps = 0
        self.go(State.COUNTDOWN)

    def start_trial(self) -> None:
        """The countdown is over: run the trial the I/O thread opened (or move on when it
        is complete already or cannot be run here)."""
        ctx = self.context
        try:
            started = self.trial.start(self.now)
        except (LockBusy, SpecChanged) as exc:
            ctx.message, started = str(exc), False
        if not started:
            self.trial = None
            ctx.index += 1
            self.next_screen()
            return
        self.sounds.play("start")
        self.go(State.RUNNING)
        self.check_focus()       # the focus went during the countdown: start paused

    def pause(self, reason: str = "pause", state: State = State.PAUSED,
              log_reason: bool = True) -> None:
        self.trial.pause(reason, self.now, log_reason)
        self.go(state)

    def device_lost(self) -> None:
        """What an unplugged joystick does to a running trial (also for screenshots)."""
        self.pause("device_lost", State.DEVICE_LOST)

    def ask_abort(self) -> None:
        self.pause("abort_dialog", State.CONFIRM_ABORT)

    def abort(self) -> None:
        self.log_event("abort")
        self.finish_trial("aborted")

    def resume(self) -> None:
        """Continue the trial, unless its device is unplugged (then: DEVICE_LOST)."""
        if not self.helm.connected:
            self.context.message = ""
            self.go(State.DEVICE_LOST)
            return
        self.trial.resume(self.now, pygame.key.get_pressed())   # a key held through it
        self.go(State.RUNNING)
        self.context.message = ""

    def keyboard_fallback(self) -> None:
        self.helm.use_keyboard()
        self.drain_helm()
        self.log_event("keyboard_fallback")
        self.resume()

    def finish_trial(self, status: str) -> None:
        ctx, trial = self.context, self.trial
        spec, folder = trial.spec, trial.session.folder
        result, job = trial.finish(status, self.now)
        ctx.last_feedback = trial.score
        ctx.results.append(result)
        self.sounds.hum(0.0)
        self.sounds.play("end")
        ctx.finished = FinishedTrial(spec, folder, job, status)
        ctx.last_finished = spec if status == "complete" else None
        ctx.index += 1
        asked = self.study.questionnaires_for(spec)
        if status == "complete" and asked:
            self.flow = QuestionnaireFlow(asked, self.settings.tlx_pairwise,
                                          kinds.kind_of(spec).subject)
            self.go(State.QUESTIONNAIRE)
        else:
            self.after_questions()

    def questions_done(self) -> None:
        record = self.flow.record()
        self.io.submit(self.life.amend, self.context.finished.folder, questionnaires=record)
        self.context.results[-1]["questionnaires"] = record
        self.flow = None
        self.after_questions()

    def after_questions(self) -> None:
        spec, status = self.context.finished.spec, self.context.finished.status
        if status == "complete" and spec.feedback:
            self.go(State.FEEDBACK)
        else:
            self.after_trial(spec)

    def after_trial(self, spec) -> None:
        ctx = self.context
        ctx.previous_feedback[spec.kind] = ctx.last_feedback
        order.skip_complete(ctx)
        if ctx.spec is None:
            self.go(State.END)
        elif spec.rest_s > 0:
            ctx.rest_left = spec.rest_s
            self.go(State.REST)
        else:
            self.next_screen()
