"""What the station's screens read: :class:`StationContext`, the session's state apart
from the running trial (participant, trial order, messages, scores to show) and the
devices a trial screen opens. Screens read it; the station and its collaborators
(ui.station.order, ui.station.running) change it."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, NamedTuple

__all__ = ["StationContext", "FinishedTrial"]


class FinishedTrial(NamedTuple):
    """The trial that just ended: its spec, log folder, the I/O job finishing it and
    its status."""

    spec: Any
    folder: Path
    job: Any
    status: str


@dataclass
class StationContext:
    """The station's session state that screens draw from.

    ``specs``/``index``: the participant's trials and the one up next; ``message``: a
    line for the volunteer or experimenter on the next screen; ``last_feedback`` and
    ``previous_feedback`` (per kind): the scores the feedback screen shows;
    ``view``: the screen of the current (or last) trial (its labels and hints);
    ``open_joystick``, ``device_index``, ``calibration_path``, ``dp_axes`` and
    ``sounds``: what a trial screen needs to build its input.
    """

    study: Any
    settings: Any
    life: Any
    sounds: Any
    open_joystick: Callable[[int | None], Any]
    device_index: int | None = None
    calibration_path: Path | None = None
    dp_axes: tuple | None = None
    participant: str | None = None
    typed: str = ""
    specs: list = field(default_factory=list)
    index: int = 0
    message: str = ""
    countdown: float = 0.0
    rest_left: float = 0.0
    last_feedback: float | None = None
    previous_feedback: dict = field(default_factory=dict)
    form_on_file: str | None = None
    last_finished: Any = None
    finished: FinishedTrial | None = None
    view: Any = None
    results: list = field(default_factory=list)

    @property
    def spec(self):
        """The trial up next (None after the last)."""
        return self.specs[self.index] if self.index < len(self.specs) else None

    def label(self, spec=None) -> str:
        """What the volunteer reads for a trial: no internal names."""
        spec = spec or self.spec
        if spec.practice:
            return "Practice trial"
        main = [s for s in self.specs if not s.practice]
        return f"Trial {main.index(spec) + 1} of {len(main)}" if spec in main else "Trial"
