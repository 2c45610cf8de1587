"""Render every station screen to PNG (``main.py trial --screenshots DIR``), for the
first trial of the protocol (course keeping or DP): participant id, participant form,
instructions, ready, countdown, the trial (and a course-change cue where the protocol
schedules one), pause, focus-loss pause, abort dialog, device lost, the
questionnaires (NASA-TLX, its pairwise comparison, the handling-qualities tree),
feedback, the experimenter's rerun choice, rest and end.

Runs the real Station under whatever video driver is active (dummy when there is
no display) with a simulated clock, scripted keys and a helm input, at 1024x768
and 1920x1080, and saves one PNG per screen and size. The participant form and the
questionnaires are switched on for the screenshots whatever the protocol says.
"""

from __future__ import annotations

import tempfile
from dataclasses import replace
from pathlib import Path

import pygame

from shiphandling.experiments.station_settings import FORM_ITEMS, QUESTIONNAIRES

from .screens import screen_for
from .station import INPUT_GUARD_S, State, Station

__all__ = ["render_screens", "SIZES"]

SIZES = ((1024, 768), (1920, 1080))


class FakeClock:
    """Monotonic time advanced by hand."""

    def __init__(self):
        self.t = 0.0

    def __call__(self) -> float:
        return self.t


def key(k, unicode=""):
    return pygame.event.Event(pygame.KEYDOWN, key=k, unicode=unicode, mod=0)


def render_screens(study, out_dir: Path, sizes=SIZES) -> list[Path]:
    out_dir = Path(out_dir)
    study = replace(study, station=replace(study.station, questionnaires=QUESTIONNAIRES,
                                           tlx_pairwise=True, participant_form=FORM_ITEMS),
                    blocks=tuple(replace(b, questionnaires=QUESTIONNAIRES)
                                 for b in study.blocks))
    saved = []
    for w, h in sizes:
        clock = FakeClock()
        with tempfile.TemporaryDirectory() as logs:
            st = Station(study, logs, participant=None, size=(w, h), clock=clock, fps=None)

            def shot(name):
                saved.append(st.screenshot(out_dir / f"{w}x{h}" / f"{name}.png"))

            def press(k, unicode=""):
                clock.t += INPUT_GUARD_S + 0.1
                st.tick()
                st.handle(key(k, unicode))

            def run(seconds, frames_per_s=30):
                for _ in range(int(seconds * frames_per_s)):
                    clock.t += 1.0 / frames_per_s
                    st.tick()
                    for ev in pygame.event.get():
                        st.handle(ev)
                    st.update(1.0 / frames_per_s)

            for ch in "P007":
                st.handle(key(ord(ch.lower()), ch))
            shot("01-participant")
            press(pygame.K_RETURN)
            shot("02-form-age")
            press(pygame.K_2)
            press(pygame.K_s)
            press(pygame.K_1)
            shot("03-form-note")
            press(pygame.K_RETURN)
            shot("04-instructions")
            press(pygame.K_SPACE)
            shot("05-ready")
            press(pygame.K_SPACE)
            clock.t += 0.5
            st.tick()
            st.update(0.5)
            shot("06-countdown")
            clock.t += 3.0
            st.tick()
            st.wait_io()
            st.update(3.0)
            for k, held, after in screen_for(st.spec).screenshot_keys:
                st.handle(key(k))
                run(held)
                st.handle(pygame.event.Event(pygame.KEYUP, key=k, mod=0))
                run(after)
            shot("07-trial")
            changes = getattr(st.spec, "course_schedule", ())[1:]
            if changes and changes[0][0] < st.spec.duration_s:
                run(max(0.0, changes[0][0] - st.session.k * st.spec.dt - 4.0))
                shot("08-course-change-cue")
            press(pygame.K_p)
            shot("09-paused")
            press(pygame.K_p)
            st.handle(pygame.event.Event(pygame.WINDOWFOCUSLOST))
            shot("10-paused-focus-lost")
            press(pygame.K_SPACE)
            press(pygame.K_ESCAPE)
            shot("11-confirm-abort")
            press(pygame.K_n)
            st.device_lost()
            shot("12-device-lost")
            press(pygame.K_k)
            run(st.session.time_left_s + 1.0, frames_per_s=20)      # to the end of the trial
            shot("13-questionnaire-tlx")
            for _ in range(6):
                press(pygame.K_RIGHT)
                press(pygame.K_DOWN)
            press(pygame.K_RETURN)
            shot("14-questionnaire-tlx-pairs")
            for _ in range(15):
                press(pygame.K_1)
            shot("15-questionnaire-handling")
            press(pygame.K_1)
            press(pygame.K_1)
            press(pygame.K_2)
            shot("16-questionnaire-handling-rating")
            press(pygame.K_2)
            ctx = st.context
            ctx.last_feedback = 1.23
            ctx.previous_feedback[ctx.finished.spec.kind] = 1.5
            st.show(State.FEEDBACK)
            shot("17-feedback")
            ctx.index = min(ctx.index, len(ctx.specs) - 1)     # a trial to talk about
            st.show(State.RERUN)
            shot("18-rerun-choice")
            ctx.rest_left = 42.0
            st.show(State.REST)
            shot("19-rest")
            st.show(State.END)
            shot("20-end")
            st.close()
        pygame.display.quit()
    return saved
