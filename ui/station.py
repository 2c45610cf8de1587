"""The station: trial flow for volunteers and the real-time loop, as a small state
machine (:class:`State`, the key table :data:`KEYS`) around the one trial life cycle
(experiments.lifecycle) that headless runs use too.

The flow is the same for every kind of trial; what is on screen during a trial and
which input is read come from the trial's screen (ui.screens, found through its
kind): the helm-and-compass screen for course keeping, the plan-view DP screen for
dynamic positioning.

Flow (driven by the protocol): participant id -> instructions -> for each trial:
ready (trial name, SPACE) -> countdown -> trial -> feedback (optional) -> rest ->
... -> end. Keys: SPACE starts/continues, P pauses (simulated time stops, logged),
ESC asks for confirmation and then aborts the trial (log kept, status aborted), or
at a between-trial screen ends the session. A joystick that disappears pauses the
trial; it continues on SPACE (joystick back) or K (keyboard).

Real-time loop: physics runs at the core's fixed dt from an accumulator fed with
wall time (ui.clock.FixedStepClock), decoupled from drawing; every step samples the
helm. Late frames, the largest step lag and time drift go into the sidecar.

Time and events are injectable (``clock``, ``script``) so tests and screenshots run
the real code under ``SDL_VIDEODRIVER=dummy`` without waiting.
"""

from __future__ import annotations

import math
import os
import time
from enum import Enum
from pathlib import Path

import pygame

from experiments import kinds
from experiments.lifecycle import LockBusy, SpecChanged, TrialLifecycle

from .clock import FixedStepClock
from .drawing.instruments import COLORS, text
from .input.devices import open_joystick
from .screens import screen_for
from .screens.course import layout

__all__ = ["Station", "State", "KEYS", "layout", "run_session", "DisplayError", "check_display"]

COUNTDOWN_S = 3.0


class DisplayError(ValueError):
    """The display the station was asked for cannot be opened."""


def check_display() -> None:
    """DisplayError when SDL fell back to a driver without a visible window (a stale
    DISPLAY with no X server behind it gives the offscreen driver) unless that driver
    was asked for (SDL_VIDEODRIVER=dummy in tests and screenshots)."""
    driver = pygame.display.get_driver()
    if driver in ("offscreen", "dummy") and os.environ.get("SDL_VIDEODRIVER", "") != driver:
        where = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY") or "(none)"
        pygame.display.quit()
        raise DisplayError(f"cannot open the display {where!r}: SDL fell back to its "
                           f"{driver!r} driver, so no window would be visible; is the X "
                           "server running, and is DISPLAY right?")


class State(Enum):
    PARTICIPANT = "participant"
    INSTRUCTIONS = "instructions"
    READY = "ready"
    COUNTDOWN = "countdown"
    RUNNING = "running"
    PAUSED = "paused"
    CONFIRM_ABORT = "confirm_abort"
    DEVICE_LOST = "device_lost"
    FEEDBACK = "feedback"
    REST = "rest"
    CONFIRM_QUIT = "confirm_quit"
    END = "end"


IN_TRIAL = (State.RUNNING, State.PAUSED, State.CONFIRM_ABORT, State.DEVICE_LOST)
"""States with an open trial session (its screen is drawn, its clock advanced)."""

KEYS = {
    State.INSTRUCTIONS: {pygame.K_SPACE: "_begin", pygame.K_ESCAPE: "_ask_quit"},
    State.READY: {pygame.K_SPACE: "_start_countdown", pygame.K_ESCAPE: "_ask_quit"},
    State.REST: {pygame.K_SPACE: "_rest_done", pygame.K_ESCAPE: "_ask_quit"},
    State.CONFIRM_QUIT: {pygame.K_y: "_end", pygame.K_n: "_back", pygame.K_ESCAPE: "_back"},
    State.RUNNING: {pygame.K_p: "_pause", pygame.K_ESCAPE: "_ask_abort"},
    State.PAUSED: {pygame.K_p: "_resume", pygame.K_SPACE: "_resume"},
    State.CONFIRM_ABORT: {pygame.K_y: "_abort", pygame.K_n: "_resume", pygame.K_ESCAPE: "_resume"},
    State.DEVICE_LOST: {pygame.K_k: "_keyboard_fallback", pygame.K_SPACE: "_resume_if_connected"},
    State.FEEDBACK: {pygame.K_SPACE: "_after_feedback"},
    State.END: {pygame.K_SPACE: "_close", pygame.K_ESCAPE: "_close", pygame.K_RETURN: "_close"},
}
"""The transition table: in a state, a key calls a Station method (its transition)."""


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
    """

    def __init__(self, study, out_dir: Path, participant: str | None = None,
                 size=(1280, 800), fullscreen: bool = False, device: int | None = None,
                 clock=time.monotonic, script=None, fps: float | None = 60.0,
                 calibration_path: Path | None = None, dp_axes=None,
                 rerun_changed: bool = False):
        self.study = study
        self.out_dir = Path(out_dir)
        self.life = TrialLifecycle(self.out_dir, rerun_changed=rerun_changed)
        self.claim = None
        self.participant = participant
        self.clock = clock
        self.script = script
        self.fps = fps
        self.device_index = device
        self.calibration_path = calibration_path
        self.dp_axes = tuple(dp_axes) if dp_axes is not None else None
        flags = pygame.RESIZABLE | (pygame.FULLSCREEN if fullscreen else 0)
        pygame.display.init()
        check_display()
        pygame.font.init()
        pygame.joystick.init()
        self.screen = pygame.display.set_mode((0, 0) if fullscreen else size, flags)
        pygame.display.set_caption(f"Helm station - {study.name}")
        self.state = State.PARTICIPANT if participant is None else State.INSTRUCTIONS
        self._return = self.state
        self.typed = ""
        self.specs = [] if participant is None else study.trials_for(participant)
        self.index = 0
        self.session = None
        self.view = None          # the running trial's screen (ui.screens)
        self.helm = None
        self.fsclock: FixedStepClock | None = None
        self.countdown = 0.0
        self.rest_left = 0.0
        self.message = ""
        self.last_feedback = None
        self.frame = 0
        self.frame_times: list[float] = []
        self.results: list[dict] = []
        self.running = True
        self._sq_err = [0.0, 0]
        self._max_lag = 0.0
        self._pacer = pygame.time.Clock()

    # ------------------------------------------------------------------ trials
    def open_joystick(self, index: int | None):
        """The joystick a trial asked for (tests replace this with a fake)."""
        return open_joystick(index)

    @property
    def spec(self):
        return self.specs[self.index] if self.index < len(self.specs) else None

    _SKIPPED = {"changed": "was recorded earlier from another spec: skipped (restart with "
                           "--rerun-changed to run it again)",
                "busy": "is being recorded by another process: skipped"}

    def _skip_complete(self) -> None:
        """Move past trials that are complete already (or cannot be run here: their log
        was made from another spec, or another process is writing them; said on the
        ready screen)."""
        while self.spec is not None:
            state = self.life.peek(self.spec)
            if state == "run":
                return
            if state in self._SKIPPED:
                self.message = f"trial {self.spec.trial} {self._SKIPPED[state]}"
            self.index += 1

    def start_trial(self) -> None:
        spec = self.spec
        try:
            self.claim = self.life.claim(spec)
        except (LockBusy, SpecChanged) as exc:
            self.message = str(exc)
            self.index += 1
            self._skip_complete()
            self.state = State.READY if self.spec is not None else State.END
            return
        if self.claim.skip:
            self.index += 1
            self._begin()
            return
        self.view = screen_for(spec)(self, spec)
        self.helm = self.view.helm
        try:
            self.session = self.life.open(self.claim, self.helm, helm_info=self.view.helm_info(),
                                          extra_meta={"interface": self.view.interface})
        except BaseException:
            self.claim.release()
            raise
        self.view.on_open(self.session)
        self.fsclock = FixedStepClock(spec.dt, target_fps=self.fps or 60.0)
        self._sq_err = [0.0, 0]
        self._max_lag = 0.0
        self.state = State.RUNNING

    def finish_trial(self, status: str) -> None:
        stats = self.fsclock.stats()
        stats["max_step_lag_s"] = self._max_lag
        self.life.finish(self.claim, self.session, status, realtime=stats)
        rms = math.sqrt(self._sq_err[0] / self._sq_err[1]) if self._sq_err[1] else float("nan")
        self.last_feedback = rms
        spec = self.spec
        self.results.append({"trial": spec.trial, "kind": spec.kind, "status": status,
                             kinds.kind_of(spec).score_name: rms,
                             "score_label": self.view.result_label.format(rms),
                             "path": str(self.session.folder), **stats})
        self.session = None
        self.index += 1
        self._skip_complete()
        if status == "complete" and spec.feedback:
            self.state = State.FEEDBACK
        else:
            self._after_trial(spec)

    def _after_trial(self, spec) -> None:
        if self.spec is None:
            self.state = State.END
        else:
            self.rest_left = spec.rest_s
            self.state = State.REST if spec.rest_s > 0 else State.READY

    # ------------------------------------------------------------ transitions
    def _begin(self) -> None:
        self._skip_complete()
        self.state = State.READY if self.spec is not None else State.END

    def _start_countdown(self) -> None:
        self.countdown, self.state = COUNTDOWN_S, State.COUNTDOWN

    def _ask_quit(self) -> None:
        self.state, self._return = State.CONFIRM_QUIT, self.state

    def _end(self) -> None:
        self.state = State.END

    def _back(self) -> None:
        self.state = self._return

    def _pause(self) -> None:
        self.state = State.PAUSED
        self.fsclock.pause()
        self.session.event("pause")

    def _ask_abort(self) -> None:
        self.state = State.CONFIRM_ABORT
        self.fsclock.pause()
        self.session.event("pause")

    def _abort(self) -> None:
        self.session.event("abort")
        self.finish_trial("aborted")

    def _resume(self) -> None:
        self.session.event("resume")
        self.fsclock.resume()
        self.state = State.RUNNING
        self.message = ""

    def _keyboard_fallback(self) -> None:
        self.helm.use_keyboard()
        self.session.event("keyboard_fallback")
        self._resume()

    def _resume_if_connected(self) -> None:
        if self.helm.connected:
            self._resume()

    def _after_feedback(self) -> None:
        self._after_trial(self.specs[self.index - 1])

    def _rest_done(self) -> None:
        if self.rest_left <= 0:
            self.state = State.READY

    def _close(self) -> None:
        self.running = False

    # ------------------------------------------------------------------ events
    def handle(self, ev) -> None:
        if ev.type == pygame.QUIT:
            if self.session is not None:
                self.finish_trial("aborted")
            self.running = False
            return
        if self.view is not None and self.state in IN_TRIAL:
            token = self.view.handle_event(ev, self.screen.get_size())
            if token and self.session is not None:
                self.session.event(token)
                if token == "device_lost" and self.state == State.RUNNING:
                    self.state = State.DEVICE_LOST
                    self.fsclock.pause()
                elif token == "device_restored":
                    self.message = "helm device reconnected: press SPACE to continue"
        if ev.type != pygame.KEYDOWN:
            return
        if self.state == State.PARTICIPANT:
            self._type(ev)
            return
        action = KEYS.get(self.state, {}).get(ev.key)
        if action:
            getattr(self, action)()

    def _type(self, ev) -> None:
        if ev.key == pygame.K_RETURN and self.typed.strip():
            self.participant = self.typed.strip()
            self.specs = self.study.trials_for(self.participant)
            self.state = State.INSTRUCTIONS
        elif ev.key == pygame.K_BACKSPACE:
            self.typed = self.typed[:-1]
        elif ev.unicode and (ev.unicode.isalnum() or ev.unicode in "-_"):
            self.typed += ev.unicode

    # -------------------------------------------------------------------- time
    def update(self, elapsed: float) -> None:
        if self.state == State.COUNTDOWN:
            self.countdown -= elapsed
            if self.countdown <= 0:
                self.start_trial()
        elif self.state == State.REST:
            self.rest_left = max(0.0, self.rest_left - elapsed)
        elif self.state in IN_TRIAL and self.session:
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
            obs = self.session.step(wall_s=self.fsclock.wall)
            if obs.t >= spec.run_in_s:
                self._sq_err[0] += kind.error_sample(obs) ** 2
                self._sq_err[1] += 1
        if self.session.done:
            self.finish_trial("complete")

    # -------------------------------------------------------------------- draw
    def draw(self) -> None:
        s = self.screen
        s.fill(COLORS["bg"])
        if self.state in IN_TRIAL and self.session:
            self._draw_trial_and_overlay()
            return
        w, h = s.get_size()
        sizes = (int(h * 0.07), int(h * 0.045), int(h * 0.032))
        getattr(self, f"_draw_{self.state.value}")(s, w, h, *sizes)

    def draw_trial(self) -> None:
        self.view.draw(self.screen, self.session.view(), self.state != State.RUNNING,
                       self.participant)

    def _draw_trial_and_overlay(self) -> None:
        s = self.screen
        w, h = s.get_size()
        big, mid = int(h * 0.07), int(h * 0.045)
        self.draw_trial()
        overlay = {State.PAUSED: ("PAUSED", "press P or SPACE to continue"),
                   State.CONFIRM_ABORT: ("Abort this trial?",
                                         "Y = abort (the log is kept)   N = continue"),
                   State.DEVICE_LOST: ("Input device disconnected", self.message or
                                       "reconnect it and press SPACE, or press K for the keyboard")}
        if self.state in overlay:
            shade = pygame.Surface((w, h), pygame.SRCALPHA)
            shade.fill((0, 0, 0, 150))
            s.blit(shade, (0, 0))
            title, line = overlay[self.state]
            text(s, title, (w / 2, h * 0.42), big, COLORS["lubber"], bold=True)
            text(s, line, (w / 2, h * 0.52), mid)

    def _draw_participant(self, s, w, h, big, mid, small) -> None:
        text(s, "Participant ID", (w / 2, h * 0.3), big, bold=True)
        box = pygame.Rect(0, 0, w * 0.4, big * 1.4)
        box.center = (w / 2, h * 0.45)
        pygame.draw.rect(s, COLORS["panel"], box, border_radius=6)
        text(s, self.typed + "_", box.center, mid)
        text(s, "type the id and press ENTER", (w / 2, h * 0.58), small, COLORS["dim"])

    def _draw_instructions(self, s, w, h, big, mid, small) -> None:
        text(s, self.study.description or self.study.name, (w / 2, h * 0.12), mid, bold=True)
        for k, line in enumerate((self.study.instructions or "").splitlines()):
            text(s, line, (w / 2, h * 0.25 + k * mid * 1.4), small + 2)
        text(s, f"participant {self.participant}: {len(self.specs)} trials", (w / 2, h * 0.75),
             small, COLORS["dim"])
        text(s, "press SPACE to begin", (w / 2, h * 0.85), mid, COLORS["lubber"], bold=True)

    def _draw_ready(self, s, w, h, big, mid, small) -> None:
        spec = self.spec
        label = "Practice trial" if spec.practice else "Next trial"
        text(s, f"{label} {self.index + 1} of {len(self.specs)}", (w / 2, h * 0.3), big, bold=True)
        text(s, f"{spec.trial}   ({spec.duration_s / 60:.0f} min)", (w / 2, h * 0.45), mid)
        if self.message:
            text(s, self.message, (w / 2, h * 0.58), small, COLORS["lubber"])
        text(s, "press SPACE to start", (w / 2, h * 0.75), mid, COLORS["lubber"], bold=True)

    def _draw_countdown(self, s, w, h, big, mid, small) -> None:
        text(s, f"{max(1, math.ceil(self.countdown))}", (w / 2, h / 2), int(h * 0.3), bold=True)
        text(s, screen_for(self.spec).countdown_hint, (w / 2, h * 0.8), mid)

    def _draw_feedback(self, s, w, h, big, mid, small) -> None:
        text(s, "Trial finished", (w / 2, h * 0.3), big, bold=True)
        label = (self.view.feedback_label if self.view else "{:.2f}").format(self.last_feedback)
        text(s, label, (w / 2, h * 0.47), mid, COLORS["lubber"])
        text(s, "press SPACE to continue", (w / 2, h * 0.75), mid)

    def _draw_rest(self, s, w, h, big, mid, small) -> None:
        text(s, "Rest", (w / 2, h * 0.3), big, bold=True)
        text(s, f"next: {self.spec.trial}", (w / 2, h * 0.45), mid)
        msg = (f"{self.rest_left:.0f} s" if self.rest_left > 0 else "press SPACE when ready")
        text(s, msg, (w / 2, h * 0.6), mid, COLORS["lubber"])

    def _draw_confirm_quit(self, s, w, h, big, mid, small) -> None:
        text(s, "End the session?", (w / 2, h * 0.3), big, COLORS["lubber"], bold=True)
        text(s, "Y = end (finished trials are saved)   N = go back", (w / 2, h * 0.5), mid)

    def _draw_end(self, s, w, h, big, mid, small) -> None:
        text(s, "Thank you!", (w / 2, h * 0.3), big, bold=True)
        done = sum(r["status"] == "complete" for r in self.results)
        text(s, f"{done} trial(s) recorded in {self.out_dir}", (w / 2, h * 0.47), small)
        text(s, "press SPACE to close", (w / 2, h * 0.75), mid, COLORS["dim"])

    # -------------------------------------------------------------------- loop
    def run(self, max_frames: int | None = None) -> list[dict]:
        """Run the session until the end screen is closed (or ``max_frames``)."""
        last = self.clock()
        while self.running and (max_frames is None or self.frame < max_frames):
            if self.script is not None:
                self.script(self.frame, self)
            for ev in pygame.event.get():
                self.handle(ev)
            now = self.clock()
            elapsed, last = now - last, now
            self.update(elapsed)
            t0 = time.perf_counter()
            self.draw()
            pygame.display.flip()
            self.frame_times.append(time.perf_counter() - t0)
            self.frame += 1
            if self.fps:
                self._pacer.tick(self.fps)
        if self.session is not None:
            self.finish_trial("aborted")
        return self.results

    def screenshot(self, path: Path) -> Path:
        self.draw()
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        pygame.image.save(self.screen, str(path))
        return path


def run_session(study, out_dir: Path, participant: str | None = None, size=(1280, 800),
                fullscreen: bool = False, device: int | None = None, calibrate: bool = False,
                dp_axes=None) -> list[dict]:
    """Open the station window, calibrate the joystick first if asked, run one
    participant's session and close the window; returns the per-trial results."""
    from .input.calibration import calibrate as calibration_screen
    from .input.devices import open_joystick

    station = Station(study, out_dir, participant=participant, size=size, dp_axes=dp_axes,
                      fullscreen=fullscreen, device=device)
    try:
        if calibrate:
            joy = open_joystick(device)
            if joy is None:
                raise ValueError("--calibrate: no joystick connected")
            calibration_screen(joy)
        return station.run()
    finally:
        pygame.quit()
