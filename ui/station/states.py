"""The station's states and what belongs to them: which ones hold an open trial, which
ignore keys for a moment after they appear, and the dialogs drawn over a trial."""

from __future__ import annotations

from enum import Enum

import pygame

__all__ = ["State", "IN_TRIAL", "GUARDED", "OVERLAYS", "COUNTDOWN_S", "INPUT_GUARD_S",
           "alert_panel", "duration_words"]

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

OVERLAYS = {
    State.PAUSED: ("PAUSED", "press P or SPACE to continue"),
    State.CONFIRM_ABORT: ("Stop this trial?", "Y = stop (what you did so far is kept)   "
                          "N = continue"),
    State.DEVICE_LOST: ("Input device disconnected",
                        "reconnect it and press SPACE, or press K to use the keyboard"),
}
"""(title, line) of the dialog drawn over a trial in these states."""


def duration_words(seconds: float) -> str:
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
