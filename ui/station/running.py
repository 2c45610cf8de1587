"""One trial at the station from its countdown to its finish: :class:`RunningTrial`.

It asks the I/O thread to claim and open the trial (experiments.trial_run.TrialRun,
the one life cycle headless runs use too) while the countdown runs, then steps the
physics at the core's fixed dt from wall time (ui.clock.FixedStepClock), logs every
event with its simulated time and its wall-clock time since the start, keeps the
pauses, the largest step lag and the running score, and hands the finish to the I/O
thread. Disk I/O never happens on the frame loop's thread.
"""

from __future__ import annotations

import math
from concurrent.futures import wait

from shiphandling.experiments import kinds
from shiphandling.experiments.nmea import attach as attach_nmea
from shiphandling.experiments.trial_run import TrialRun

from ..clock import FixedStepClock

__all__ = ["RunningTrial"]


def _open_job(io, life, spec, helm, helm_info, extra):
    """I/O thread: claim and open a trial: its TrialRun and the opened session, None when
    it is complete already (LockBusy when another process writes it)."""
    run = TrialRun(life, spec)
    if run.claim(raise_busy=True) is not None:        # complete already
        return run, None
    session = run.open(helm, helm_info=helm_info, extra_meta=extra, background=True,
                       index=False)
    io.submit(run.index_running)    # after this job, before finish
    return run, session


class RunningTrial:
    """The trial of ``spec`` on its screen ``view``; opening starts at construction."""

    def __init__(self, io, life, spec, view, extra_meta: dict, nmea, fps: float | None):
        self.spec, self.view, self.helm = spec, view, view.helm
        self.io, self.nmea, self.fps = io, nmea, fps
        self.opening = io.submit(_open_job, io, life, spec, self.helm, view.helm_info(),
                                 {"interface": view.interface, **extra_meta})
        self.run = self.session = self.fsclock = self.feed = None
        self.kind = kinds.kind_of(spec)
        self.sq_err = [0.0, 0]
        self.max_lag = 0.0
        self.t0 = 0.0
        self.pause_start: tuple[float, float, str] | None = None
        self.pauses: list[dict] = []
        self.done = False
        """True once finished (the station then has no open session)."""

    def opened(self) -> bool:
        """Whether the I/O thread has opened the trial; waits at most 50 ms for it (the
        frame loop goes on drawing "preparing" while a slow disk keeps it longer, and the
        wait hands the interpreter to the I/O thread, which an unpaced loop would starve)."""
        wait([self.opening], timeout=0.05)
        return self.opening.done()

    def start(self, now: float) -> bool:
        """The countdown is over: start the opened trial at ``now``; False when it was
        complete already. LockBusy or SpecChanged when it cannot be run here."""
        self.run, self.session = self.opening.result()
        if self.session is None:
            return False
        self.view.on_open(self.session)
        self.feed = attach_nmea(self.session, kinds.nmea_feed(self.spec, self.session.columns,
                                                              self.nmea))
        self.fsclock = FixedStepClock(self.spec.dt, target_fps=self.fps or 60.0)
        self.t0 = now
        self.session.mark_started()          # start_utc: wall_s = 0 is this frame
        return True

    def wall(self, now: float) -> float:
        """Wall-clock seconds since the trial started (pauses included)."""
        return now - self.t0

    def event(self, token: str, now: float) -> None:
        self.session.event(token, wall_s=self.wall(now))

    def pause(self, reason: str, now: float, log_reason: bool = True) -> None:
        """Stop simulated time (``reason`` logged unless it is a plain pause)."""
        self.helm.release_all()
        self.fsclock.pause()
        if reason != "pause" and log_reason:
            self.event(reason, now)
        self.event("pause", now)
        if self.pause_start is None:
            self.pause_start = (self.session.k * self.spec.dt, self.wall(now), reason)

    @property
    def paused_by(self) -> str | None:
        return self.pause_start[2] if self.pause_start else None

    def end_pause(self, now: float) -> None:
        t, w, reason = self.pause_start
        self.pauses.append({"t_s": t, "wall_s": w, "duration_s": self.wall(now) - w,
                            "reason": reason})
        self.pause_start = None

    def resume(self, now: float, pressed) -> None:
        """Continue after a pause; ``pressed`` (pygame.key.get_pressed()) are the keys held
        through it."""
        self.event("resume", now)
        self.end_pause(now)
        self.helm.release_all()
        self.helm.hold_pressed(pressed)
        self.fsclock.resume()

    def step(self, elapsed: float, now: float) -> None:
        """Advance the physics by the whole steps ``elapsed`` wall seconds hold."""
        n = self.fsclock.advance(elapsed)
        spec = self.session.spec
        for _ in range(n):
            if self.session.done:
                break
            self.max_lag = max(self.max_lag, self.fsclock.wall - self.session.k * spec.dt)
            obs = self.session.step(wall_s=self.wall(now))     # the events' clock
            if obs.t >= spec.run_in_s:
                self.sq_err[0] += self.kind.error_sample(obs) ** 2
                self.sq_err[1] += 1
            for token in self.view.after_step(obs):
                self.event(token, now)

    @property
    def score(self) -> float:
        """The rms of the kind's error sample after the run-in (nan before)."""
        return math.sqrt(self.sq_err[0] / self.sq_err[1]) if self.sq_err[1] else float("nan")

    def finish(self, status: str, now: float):
        """Hand the finish to the I/O thread: (result row, the finishing job)."""
        self.done = True
        stats = self.fsclock.stats()
        stats["max_step_lag_s"] = self.max_lag
        if self.pause_start is not None:
            self.end_pause(now)
        pause_total = sum(p["duration_s"] for p in self.pauses)
        spec, rms = self.spec, self.score
        shown = {"name": self.kind.score_name, "value": rms if math.isfinite(rms) else None}
        job = self.io.submit(self.run.finish, status, realtime=stats, pauses=list(self.pauses),
                             pause_total_s=pause_total, station_score=shown)
        result = {"trial": spec.trial, "kind": spec.kind, "status": status,
                  self.kind.score_name: rms,
                  "score_label": self.view.result_label.format(rms),
                  "path": str(self.session.folder), "pause_total_s": pause_total, **stats}
        if self.feed is not None:
            self.feed.close()
            result["nmea"] = self.feed.report()
            self.feed = None
        return result, job
