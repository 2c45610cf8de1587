"""The station's between-trial screens, drawn from a StationContext only: participant
id, instructions, ready, the experimenter's rerun choice, countdown, feedback, rest,
the quit dialog and the end. :data:`PAGES` maps a state to its drawing function
``draw(surface, ctx, w, h, big, mid, small)``."""

from __future__ import annotations

import math

import pygame

from ..drawing.instruments import COLORS, draw_alert_panel, text
from .context import StationContext
from .states import OVERLAYS, State, alert_panel, duration_words

__all__ = ["PAGES", "draw_overlay"]


def draw_participant(s, ctx: StationContext, w, h, big, mid, small) -> None:
    text(s, "Participant ID", (w / 2, h * 0.3), big, bold=True)
    box = pygame.Rect(0, 0, w * 0.4, big * 1.4)
    box.center = (w / 2, h * 0.45)
    pygame.draw.rect(s, COLORS["panel"], box, border_radius=6)
    text(s, ctx.typed + "_", box.center, mid)
    text(s, ctx.message or "the experimenter types the id and presses ENTER",
         (w / 2, h * 0.58), small, COLORS["dim"])


def draw_instructions(s, ctx: StationContext, w, h, big, mid, small) -> None:
    study = ctx.study
    text(s, study.description or "Welcome", (w / 2, h * 0.12), mid, bold=True)
    for k, line in enumerate((study.instructions or "").splitlines()):
        text(s, line, (w / 2, h * 0.25 + k * small * 1.5), small)
    n = len([x for x in ctx.specs if not x.practice])
    practice = len(ctx.specs) - n
    text(s, f"{n} trial{'s' if n != 1 else ''}"
         + (f" after {practice} practice trial{'s' if practice != 1 else ''}"
            if practice else ""),
         (w / 2, h * 0.75), small, COLORS["dim"])
    text(s, "press SPACE to begin", (w / 2, h * 0.85), mid, COLORS["lubber"], bold=True)
    if ctx.form_on_file is not None:
        text(s, f"participant form answered on {ctx.form_on_file}: kept "
             "(experimenter: F to ask it again)", (w / 2, h * 0.93), small, COLORS["dim"])


def draw_ready(s, ctx: StationContext, w, h, big, mid, small) -> None:
    text(s, ctx.label(), (w / 2, h * 0.3), big, bold=True)
    text(s, duration_words(ctx.spec.duration_s), (w / 2, h * 0.42), mid)
    if ctx.message:
        text(s, ctx.message, (w / 2, h * 0.55), small, COLORS["alert"])
    text(s, "press SPACE to start", (w / 2, h * 0.72), mid, COLORS["lubber"], bold=True)
    if ctx.last_finished is not None and ctx.last_finished.practice:
        text(s, "R: do the practice trial once more", (w / 2, h * 0.82), small, COLORS["dim"])


def draw_rerun(s, ctx: StationContext, w, h, big, mid, small) -> None:
    prev = ctx.life.previous(ctx.spec) or {}
    status = {"aborted": "stopped", "incomplete": "interrupted"}.get(prev.get("status"),
                                                                       "not finished")
    done = prev.get("n_samples")
    took = f" after {done * ctx.spec.dt / 60:.1f} min" if isinstance(done, int) else ""
    text(s, "For the experimenter", (w / 2, h * 0.2), big, COLORS["alert"], bold=True)
    text(s, f"{ctx.label()} was started before and {status}{took}.", (w / 2, h * 0.36), mid)
    text(s, "S = run it again with the same disturbance", (w / 2, h * 0.5), small)
    text(s, "N = run it again with a new disturbance (its seed is logged)", (w / 2, h * 0.58),
         small)
    text(s, "ESC = skip it", (w / 2, h * 0.66), small)
    text(s, "the earlier attempt is kept", (w / 2, h * 0.8), small, COLORS["dim"])


def draw_countdown(s, ctx: StationContext, w, h, big, mid, small) -> None:
    if ctx.countdown <= 0:
        text(s, "preparing the trial ...", (w / 2, h / 2), mid)
        return
    text(s, f"{max(1, math.ceil(ctx.countdown))}", (w / 2, h / 2), int(h * 0.3), bold=True)
    text(s, ctx.view.countdown_hint if ctx.view else "", (w / 2, h * 0.8), mid)


def draw_feedback(s, ctx: StationContext, w, h, big, mid, small) -> None:
    text(s, "Trial finished", (w / 2, h * 0.3), big, bold=True)
    label = (ctx.view.feedback_label if ctx.view else "{:.2f}").format(ctx.last_feedback)
    text(s, label, (w / 2, h * 0.45), mid, COLORS["lubber"])
    prev = ctx.previous_feedback.get(ctx.finished.spec.kind)
    if prev is not None and math.isfinite(prev):
        shown = (ctx.view.score_format if ctx.view else "{:.2f}").format(prev)
        text(s, f"(your previous trial: {shown})", (w / 2, h * 0.53), small, COLORS["dim"])
    text(s, "press SPACE to continue", (w / 2, h * 0.75), mid)


def draw_rest(s, ctx: StationContext, w, h, big, mid, small) -> None:
    text(s, "Take a rest", (w / 2, h * 0.3), big, bold=True)
    text(s, f"next: {ctx.label()}", (w / 2, h * 0.45), mid)
    msg = f"{ctx.rest_left:.0f} s" if ctx.rest_left > 0 else "press SPACE when ready"
    text(s, msg, (w / 2, h * 0.6), mid, COLORS["lubber"])


def draw_confirm_quit(s, ctx: StationContext, w, h, big, mid, small) -> None:
    text(s, "End the session?", (w / 2, h * 0.3), big, COLORS["alert"], bold=True)
    text(s, "Y = end (finished trials are saved)   N = go back", (w / 2, h * 0.5), mid)


def draw_end(s, ctx: StationContext, w, h, big, mid, small) -> None:
    text(s, "Thank you!", (w / 2, h * 0.3), big, bold=True)
    done = sum(r["status"] == "complete" for r in ctx.results)
    text(s, f"You completed {done} trial(s).", (w / 2, h * 0.45), mid)
    text(s, "press SPACE to close", (w / 2, h * 0.75), mid, COLORS["dim"])


PAGES = {State.PARTICIPANT: draw_participant, State.INSTRUCTIONS: draw_instructions,
         State.READY: draw_ready, State.RERUN: draw_rerun, State.COUNTDOWN: draw_countdown,
         State.FEEDBACK: draw_feedback, State.REST: draw_rest,
         State.CONFIRM_QUIT: draw_confirm_quit, State.END: draw_end}
"""The drawing function of each between-trial state."""


def draw_overlay(s, state: State, message: str, paused_by: str | None, big, mid) -> None:
    """The dialog over a paused trial (:data:`OVERLAYS`), on a shade over the trial."""
    w, h = s.get_size()
    shade = pygame.Surface((w, h), pygame.SRCALPHA)
    shade.fill((0, 0, 0, 150))
    s.blit(shade, (0, 0))
    title, line = OVERLAYS[state]
    if state == State.PAUSED and paused_by == "focus_lost":
        title = "PAUSED: the window lost focus"
    # solid: no dial shows through the text
    draw_alert_panel(s, alert_panel(w, h), title, message or line, big, mid)
