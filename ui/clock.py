"""Fixed-step clock for the real-time loop (no pygame, testable without a clock).

The UI loop hands :meth:`FixedStepClock.advance` the elapsed wall time of each
frame; it returns how many fixed physics steps are due, so simulated time tracks
wall time to within one step however irregular the frames are. Rendering may
interpolate with :attr:`alpha`. ``pause``/``resume`` stop simulated time. A frame
that is later than ``late_factor`` x the target frame time is counted as late.
"""

from __future__ import annotations

__all__ = ["FixedStepClock", "FrameClock"]


class FixedStepClock:
    """Accumulator of wall time in whole steps of ``dt`` (s)."""

    def __init__(self, dt: float, target_fps: float = 60.0, late_factor: float = 1.5,
                 max_steps_per_frame: int = 200):
        if not dt > 0:
            raise ValueError(f"dt must be > 0 s, got {dt!r}")
        self.dt = dt
        self.frame_budget = late_factor / target_fps
        self.max_steps = max_steps_per_frame
        self.accumulator = 0.0
        self.wall = 0.0            # wall time run (excluding pauses), s
        self.steps = 0             # steps handed out
        self.frames = 0
        self.late_frames = 0
        self.max_drift = 0.0       # max |steps * dt - wall| seen after a frame, s
        self.paused = False

    def advance(self, elapsed: float) -> int:
        """Account one frame of ``elapsed`` wall seconds; return the steps now due."""
        if elapsed < 0:
            raise ValueError(f"elapsed wall time must be >= 0 s, got {elapsed!r}")
        self.frames += 1
        if elapsed > self.frame_budget:
            self.late_frames += 1
        if self.paused:
            return 0
        self.wall += elapsed
        self.accumulator += elapsed
        n = int(self.accumulator / self.dt + 1e-9)
        n = min(n, self.max_steps)
        self.accumulator -= n * self.dt
        self.steps += n
        self.max_drift = max(self.max_drift, abs(self.steps * self.dt - self.wall))
        return n

    @property
    def alpha(self) -> float:
        """Fraction of a step accumulated but not yet simulated (for drawing only)."""
        return self.accumulator / self.dt

    def pause(self) -> None:
        self.paused = True

    def resume(self) -> None:
        self.paused = False

    def stats(self) -> dict:
        return {"frames": self.frames, "late_frames": self.late_frames,
                "physics_steps": self.steps, "wall_s": self.wall,
                "max_drift_s": self.max_drift}


class FrameClock:
    """A monotonic clock that advances one frame (1/fps s) per call: hands the
    station an exact 60 fps without waiting (tests, benchmarks)."""

    def __init__(self, fps: float = 60.0):
        self.t, self.step = 0.0, 1.0 / fps

    def __call__(self) -> float:
        self.t += self.step
        return self.t
