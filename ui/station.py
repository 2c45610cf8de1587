"""The station: trial flow for volunteers and the real-time loop.

The flow is the same for every kind of trial; what is on screen during a trial and
which input is read come from the trial's screen (:data:`SCREENS`): the
helm-and-compass screen for course keeping (ui.course_screen), the plan-view DP
screen for dynamic positioning (ui.dp_screen).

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
import time
from pathlib import Path

import pygame

from experiments.catalogue import Catalogue
from experiments.runner import is_complete, move_aside, trial_folder

from .clock import FixedStepClock
from .course_screen import CourseKeepingScreen, layout
from .dp_screen import DPScreen
from .helm_input import Calibration, load_calibration, save_calibration
from .instruments import COLORS, text

__all__ = ["Station", "layout", "SCREENS"]

COUNTDOWN_S = 3.0


SCREENS = {"course": CourseKeepingScreen, "dp": DPScreen}
"""The trial screen of each kind of trial spec."""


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
        Joystick axes for the DP command (X, Y, N); None: ui.dp_input.AXES.
    """

    def __init__(self, study, out_dir: Path, participant: str | None = None,
                 size=(1280, 800), fullscreen: bool = False, device: int | None = None,
                 clock=time.monotonic, script=None, fps: float | None = 60.0,
                 calibration_path: Path | None = None, dp_axes=None):
        self.study = study
        self.out_dir = Path(out_dir)
        self.participant = participant
        self.clock = clock
        self.script = script
        self.fps = fps
        self.device_index = device
        self.calibration_path = calibration_path
        self.dp_axes = tuple(dp_axes) if dp_axes is not None else None
        flags = pygame.RESIZABLE | (pygame.FULLSCREEN if fullscreen else 0)
        pygame.display.init()
        pygame.font.init()
        pygame.joystick.init()
        self.screen = pygame.display.set_mode((0, 0) if fullscreen else size, flags)
        pygame.display.set_caption(f"Helm station - {study.name}")
        self.state = "participant" if participant is None else "instructions"
        self.typed = ""
        self.specs = [] if participant is None else study.trials_for(participant)
        self.index = 0
        self.session = None
        self.view = None          # the running trial's screen (SCREENS)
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
        self._pacer = pygame.time.Clock()

    # ------------------------------------------------------------------ trials
    @property
    def spec(self):
        return self.specs[self.index] if self.index < len(self.specs) else None

    def _open_joystick(self):
        if pygame.joystick.get_count() == 0:
            return None
        idx = self.device_index or 0
        if idx >= pygame.joystick.get_count():
            return None
        return pygame.joystick.Joystick(idx)

    def _skip_complete(self) -> None:
        while self.spec is not None and is_complete(trial_folder(self.out_dir, self.spec)):
            self.index += 1

    def start_trial(self) -> None:
        spec = self.spec
        folder = trial_folder(self.out_dir, spec)
        if folder.exists():
            move_aside(folder)
        self.view = SCREENS[spec.kind](self, spec)
        self.helm = self.view.helm
        self.session = self.view.open_session(folder)
        self.fsclock = FixedStepClock(spec.dt, target_fps=self.fps or 60.0)
        self._sq_err = [0.0, 0]
        self._max_lag = 0.0
        self.state = "running"

    def finish_trial(self, status: str) -> None:
        stats = self.fsclock.stats()
        stats["max_step_lag_s"] = self._max_lag
        meta = self.session.finish(status, realtime=stats)
        with Catalogue(self.out_dir) as cat:
            cat.record(self.session.folder, meta)
        rms = math.sqrt(self._sq_err[0] / self._sq_err[1]) if self._sq_err[1] else float("nan")
        self.last_feedback = rms
        self.results.append({"trial": self.spec.trial, "kind": self.spec.kind, "status": status,
                             self.view.score_name: rms, "path": str(self.session.folder), **stats})
        self.session = None
        spec = self.spec
        self.index += 1
        self._skip_complete()
        if status == "complete" and spec.feedback:
            self.state = "feedback"
        else:
            self._after_trial(spec)

    def _after_trial(self, spec) -> None:
        if self.spec is None:
            self.state = "end"
        else:
            self.rest_left = spec.rest_s
            self.state = "rest" if spec.rest_s > 0 else "ready"

    # ------------------------------------------------------------------ events
    def handle(self, ev) -> None:
        if ev.type == pygame.QUIT:
            if self.session is not None:
                self.finish_trial("aborted")
            self.running = False
            return
        if self.view is not None and self.state in ("running", "paused", "device_lost"):
            token = self.view.handle_event(ev, self.screen.get_size())
            if token and self.session is not None:
                self.session.event(token)
                if token == "device_lost" and self.state == "running":
                    self.state = "device_lost"
                    self.fsclock.pause()
                elif token == "device_restored":
                    self.message = "helm device reconnected: press SPACE to continue"
        if ev.type != pygame.KEYDOWN:
            return
        key = ev.key
        st = self.state
        if st == "participant":
            if key == pygame.K_RETURN and self.typed.strip():
                self.participant = self.typed.strip()
                self.specs = self.study.trials_for(self.participant)
                self.state = "instructions"
            elif key == pygame.K_BACKSPACE:
                self.typed = self.typed[:-1]
            elif ev.unicode and (ev.unicode.isalnum() or ev.unicode in "-_"):
                self.typed += ev.unicode
        elif st in ("instructions", "ready") and key == pygame.K_SPACE:
            if st == "instructions":
                self._skip_complete()
                self.state = "ready" if self.spec is not None else "end"
            else:
                self.countdown, self.state = COUNTDOWN_S, "countdown"
        elif st in ("instructions", "ready", "rest") and key == pygame.K_ESCAPE:
            self.state, self._return = "confirm_quit", st
        elif st == "confirm_quit":
            if key == pygame.K_y:
                self.state = "end"
            elif key in (pygame.K_n, pygame.K_ESCAPE):
                self.state = self._return
        elif st == "running":
            if key == pygame.K_p:
                self.state = "paused"
                self.fsclock.pause()
                self.session.event("pause")
            elif key == pygame.K_ESCAPE:
                self.state = "confirm_abort"
                self.fsclock.pause()
                self.session.event("pause")
        elif st == "paused" and key in (pygame.K_p, pygame.K_SPACE):
            self._resume()
        elif st == "confirm_abort":
            if key == pygame.K_y:
                self.session.event("abort")
                self.finish_trial("aborted")
            elif key in (pygame.K_n, pygame.K_ESCAPE):
                self._resume()
        elif st == "device_lost":
            if key == pygame.K_k:
                self.helm.use_keyboard()
                self.session.event("keyboard_fallback")
                self._resume()
            elif key == pygame.K_SPACE and self.helm.connected:
                self._resume()
        elif st == "feedback" and key == pygame.K_SPACE:
            self._after_trial(self.specs[self.index - 1])
        elif st == "rest" and key == pygame.K_SPACE and self.rest_left <= 0:
            self.state = "ready"
        elif st == "end" and key in (pygame.K_SPACE, pygame.K_ESCAPE, pygame.K_RETURN):
            self.running = False

    def _resume(self) -> None:
        self.session.event("resume")
        self.fsclock.resume()
        self.state = "running"
        self.message = ""

    # -------------------------------------------------------------------- time
    def update(self, elapsed: float) -> None:
        if self.state == "countdown":
            self.countdown -= elapsed
            if self.countdown <= 0:
                self.start_trial()
        elif self.state == "rest":
            self.rest_left = max(0.0, self.rest_left - elapsed)
        elif self.state in ("running", "paused", "confirm_abort", "device_lost") and self.session:
            n = self.fsclock.advance(elapsed)
            run_in = self.session.spec.run_in_s
            for _ in range(n):
                if self.session.done:
                    break
                lag = self.fsclock.wall - self.session.k * self.session.spec.dt
                self._max_lag = max(self._max_lag, lag)
                obs = self.session.step(wall_s=self.fsclock.wall)
                if obs.t >= run_in:
                    self._sq_err[0] += self.view.error_sample(obs) ** 2
                    self._sq_err[1] += 1
            if self.session.done:
                self.finish_trial("complete")

    # -------------------------------------------------------------------- draw
    def draw(self) -> None:
        s = self.screen
        s.fill(COLORS["bg"])
        w, h = s.get_size()
        big, mid, small = int(h * 0.07), int(h * 0.045), int(h * 0.032)
        st = self.state
        if st in ("running", "paused", "confirm_abort", "device_lost") and self.session:
            self.draw_trial()
            overlay = {"paused": ("PAUSED", "press P or SPACE to continue"),
                       "confirm_abort": ("Abort this trial?", "Y = abort (the log is kept)   N = continue"),
                       "device_lost": ("Input device disconnected",
                                       self.message or "reconnect it and press SPACE, or press K for the keyboard")}
            if st in overlay:
                shade = pygame.Surface((w, h), pygame.SRCALPHA)
                shade.fill((0, 0, 0, 150))
                s.blit(shade, (0, 0))
                text(s, overlay[st][0], (w / 2, h * 0.42), big, COLORS["lubber"], bold=True)
                text(s, overlay[st][1], (w / 2, h * 0.52), mid)
            return
        center = (w / 2, h * 0.3)
        if st == "participant":
            text(s, "Participant ID", center, big, bold=True)
            box = pygame.Rect(0, 0, w * 0.4, big * 1.4)
            box.center = (w / 2, h * 0.45)
            pygame.draw.rect(s, COLORS["panel"], box, border_radius=6)
            text(s, self.typed + "_", box.center, mid)
            text(s, "type the id and press ENTER", (w / 2, h * 0.58), small, COLORS["dim"])
        elif st == "instructions":
            text(s, self.study.description or self.study.name, (w / 2, h * 0.12), mid, bold=True)
            for k, line in enumerate((self.study.instructions or "").splitlines()):
                text(s, line, (w / 2, h * 0.25 + k * mid * 1.4), small + 2)
            text(s, f"participant {self.participant}: {len(self.specs)} trials", (w / 2, h * 0.75),
                 small, COLORS["dim"])
            text(s, "press SPACE to begin", (w / 2, h * 0.85), mid, COLORS["lubber"], bold=True)
        elif st == "ready":
            spec = self.spec
            label = "Practice trial" if spec.practice else "Next trial"
            text(s, f"{label} {self.index + 1} of {len(self.specs)}", center, big, bold=True)
            text(s, f"{spec.trial}   ({spec.duration_s / 60:.0f} min)", (w / 2, h * 0.45), mid)
            if self.message:
                text(s, self.message, (w / 2, h * 0.58), small, COLORS["lubber"])
            text(s, "press SPACE to start", (w / 2, h * 0.75), mid, COLORS["lubber"], bold=True)
        elif st == "countdown":
            text(s, f"{max(1, math.ceil(self.countdown))}", (w / 2, h / 2), int(h * 0.3), bold=True)
            text(s, SCREENS[self.spec.kind].countdown_hint, (w / 2, h * 0.8), mid)
        elif st == "feedback":
            text(s, "Trial finished", center, big, bold=True)
            label = (self.view.feedback_label if self.view else "{:.2f}").format(self.last_feedback)
            text(s, label, (w / 2, h * 0.47), mid, COLORS["lubber"])
            text(s, "press SPACE to continue", (w / 2, h * 0.75), mid)
        elif st == "rest":
            text(s, "Rest", center, big, bold=True)
            text(s, f"next: {self.spec.trial}", (w / 2, h * 0.45), mid)
            msg = (f"{self.rest_left:.0f} s" if self.rest_left > 0 else "press SPACE when ready")
            text(s, msg, (w / 2, h * 0.6), mid, COLORS["lubber"])
        elif st == "confirm_quit":
            text(s, "End the session?", center, big, COLORS["lubber"], bold=True)
            text(s, "Y = end (finished trials are saved)   N = go back", (w / 2, h * 0.5), mid)
        elif st == "end":
            text(s, "Thank you!", center, big, bold=True)
            done = sum(r["status"] == "complete" for r in self.results)
            text(s, f"{done} trial(s) recorded in {self.out_dir}", (w / 2, h * 0.47), small)
            text(s, "press SPACE to close", (w / 2, h * 0.75), mid, COLORS["dim"])

    def draw_trial(self) -> None:
        self.view.draw(self.screen, self.session, self.state != "running", self.participant)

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


def calibrate(joystick, path: Path | None = None, clock=time.monotonic) -> Calibration:
    """Interactive calibration screen: centre, full left, full right (SPACE each)."""
    screen = pygame.display.get_surface()
    steps = ["centre the wheel", "turn fully LEFT (port)", "turn fully RIGHT (starboard)"]
    values = []
    while len(values) < 3:
        for ev in pygame.event.get():
            if ev.type == pygame.KEYDOWN and ev.key == pygame.K_SPACE and len(values) < 3:
                values.append(float(joystick.get_axis(0)))
            elif ev.type == pygame.KEYDOWN and ev.key == pygame.K_ESCAPE:
                return load_calibration(joystick.get_name(), path)
        if len(values) == 3:
            break
        w, h = screen.get_size()
        screen.fill(COLORS["bg"])
        text(screen, f"Calibrating {joystick.get_name()}", (w / 2, h * 0.25), int(h * 0.06), bold=True)
        text(screen, f"{steps[len(values)]}, then press SPACE", (w / 2, h * 0.45), int(h * 0.045))
        text(screen, f"axis 0 = {joystick.get_axis(0):+.3f}", (w / 2, h * 0.6), int(h * 0.045),
             COLORS["lubber"])
        pygame.display.flip()
    cal = Calibration(center=values[0], left=values[1], right=values[2])
    save_calibration(joystick.get_name(), cal, path)
    return cal
