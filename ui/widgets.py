"""Input widgets for the between-trial screens (participant form, questionnaires),
answered with the mouse or the keys, drawn at any window size with text of at least
2.5 % of its height. Each widget has ``handle_event(ev, size) -> bool`` (True when it
is answered) and ``draw(surface)``; its answer is ``value`` (:data:`SKIPPED` when the
person skipped it explicitly, with S)."""

from __future__ import annotations

import pygame

from shiphandling.experiments.participants import SKIPPED

from .drawing.instruments import COLORS, text

__all__ = ["ChoiceList", "TextEntry", "SliderSet", "SKIPPED", "font_sizes"]


def font_sizes(h: int) -> tuple[int, int, int]:
    """(title, body, small) text heights for a window ``h`` px high (small >= 2.5 %)."""
    return max(24, int(h * 0.055)), max(20, int(h * 0.038)), max(18, int(h * 0.028))


def _moved(ev, cursor: int | None, n: int) -> int | None:
    """The cursor after UP/DOWN (wrapping over ``n`` items; from no cursor, DOWN goes to
    the first and UP to the last); unchanged otherwise."""
    step = {pygame.K_DOWN: 1, pygame.K_UP: -1}.get(ev.key, 0)
    if cursor is None:
        return None if not step else (0 if step > 0 else n - 1)
    return (cursor + step) % n


def _skipped(ev, widget) -> bool:
    """S on a skippable widget: its value becomes SKIPPED."""
    if ev.key == pygame.K_s and widget.skippable:
        widget.value = SKIPPED
        return True
    return False


def _heading(surface, title: str, y: float) -> tuple:
    """The screen's title at ``y`` of its height; returns (w, h, big, mid, small)."""
    w, h = surface.get_size()
    big, mid, small = font_sizes(h)
    text(surface, title, (w / 2, h * y), big, bold=True)
    return w, h, big, mid, small


def _footer(surface, msg: str) -> None:
    w, h = surface.get_size()
    text(surface, msg, (w / 2, h * 0.93), font_sizes(h)[2], COLORS["dim"])


class ChoiceList:
    """One question with a list of answers: click one, or press its number (or
    UP/DOWN and ENTER); S skips when ``skippable``. Nothing is selected at first, so a
    stray ENTER answers nothing."""

    def __init__(self, title: str, question: str, choices, skippable: bool = True,
                 note: str = "", numbers=None):
        self.title, self.question, self.choices = title, question, list(choices)
        self.skippable, self.note = skippable, note
        self.cursor, self.value = None, None
        self.numbered = numbers is not None
        """Choices that carry their own numbers (a rating 7-9: keys 7, 8, 9, and 0 for
        10); otherwise they are numbered 1.. on screen and by key."""
        self.numbers = list(numbers) if numbers is not None else list(range(1, len(choices) + 1))

    def _rects(self, size):
        w, h = size
        bh = min(h * 0.085, h * 0.55 / max(len(self.choices), 1))
        top = h * 0.34
        return [pygame.Rect(int(w * 0.18), int(top + i * bh * 1.12), int(w * 0.64), int(bh))
                for i in range(len(self.choices))]

    def handle_event(self, ev, size) -> bool:
        if ev.type == pygame.MOUSEBUTTONDOWN and ev.button == 1:
            for i, r in enumerate(self._rects(size)):
                if r.collidepoint(ev.pos):
                    self.value = self.choices[i]
                    return True
        elif ev.type == pygame.KEYDOWN:
            if pygame.K_0 <= ev.key <= pygame.K_9:
                digit = ev.key - pygame.K_0
                hit = [i for i, n in enumerate(self.numbers) if n % 10 == digit]
                if hit:
                    self.value = self.choices[hit[0]]
                    return True
            self.cursor = _moved(ev, self.cursor, len(self.choices))
            if ev.key in (pygame.K_RETURN, pygame.K_KP_ENTER) and self.cursor is not None:
                self.value = self.choices[self.cursor]
                return True
            return _skipped(ev, self)
        return False

    def draw(self, surface) -> None:
        w, h, big, mid, small = _heading(surface, self.title, 0.1)
        text(surface, self.question, (w / 2, h * 0.21), mid)
        if self.note:
            text(surface, self.note, (w / 2, h * 0.27), small, COLORS["dim"])
        for i, (r, c) in enumerate(zip(self._rects(surface.get_size()), self.choices)):
            pygame.draw.rect(surface, COLORS["panel"], r, border_radius=8)
            if i == self.cursor:
                pygame.draw.rect(surface, COLORS["setpoint"], r, 3, border_radius=8)
            label = c if self.numbered else f"{self.numbers[i]}   {c}"
            text(surface, label, (r.left + 20, r.centery), small, anchor="midleft")
        _footer(surface, "click an answer or press its number"
                + ("  -  S: skip this question" if self.skippable else ""))


class TextEntry:
    """A free-text answer: type, ENTER to finish (ENTER on nothing skips it)."""

    def __init__(self, title: str, question: str, max_chars: int = 200):
        self.title, self.question, self.max_chars = title, question, max_chars
        self.typed, self.value = "", None

    def handle_event(self, ev, size) -> bool:
        if ev.type != pygame.KEYDOWN:
            return False
        if ev.key in (pygame.K_RETURN, pygame.K_KP_ENTER):
            self.value = self.typed.strip() or SKIPPED
            return True
        if ev.key == pygame.K_BACKSPACE:
            self.typed = self.typed[:-1]
        elif ev.unicode and ev.unicode.isprintable() and len(self.typed) < self.max_chars:
            self.typed += ev.unicode
        return False

    def draw(self, surface) -> None:
        w, h, big, mid, small = _heading(surface, self.title, 0.1)
        text(surface, self.question, (w / 2, h * 0.25), mid)
        box = pygame.Rect(int(w * 0.1), int(h * 0.38), int(w * 0.8), int(mid * 1.8))
        pygame.draw.rect(surface, COLORS["panel"], box, border_radius=6)
        shown = self.typed[-int(w * 0.8 / (small * 0.5)):]
        text(surface, shown + "_", (box.left + 14, box.centery), small, anchor="midleft")
        _footer(surface, "type, then ENTER  -  ENTER on an empty line skips this question")


class SliderSet:
    """Several 0-100 scales in steps of ``step``: click a scale to set it, or UP/DOWN to
    choose one and LEFT/RIGHT to move it; ENTER when every scale is set; S skips."""

    def __init__(self, title: str, scales, step: int = 5, skippable: bool = True):
        self.title, self.scales, self.step = title, list(scales), step
        self.skippable = skippable
        self.values: dict[str, int] = {}
        self.cursor, self.value = 0, None

    def _bars(self, size):
        w, h = size
        row = h * 0.72 / len(self.scales)
        return [pygame.Rect(int(w * 0.12), int(h * 0.17 + i * row + row * 0.36), int(w * 0.76),
                            max(10, int(row * 0.2))) for i in range(len(self.scales))]

    def handle_event(self, ev, size) -> bool:
        keys = [s[0] for s in self.scales]
        if ev.type == pygame.MOUSEBUTTONDOWN and ev.button == 1:
            for i, bar in enumerate(self._bars(size)):
                if bar.inflate(0, bar.h * 2).collidepoint(ev.pos):
                    frac = min(1.0, max(0.0, (ev.pos[0] - bar.left) / bar.w))
                    self.values[keys[i]] = int(round(frac * 100 / self.step) * self.step)
                    self.cursor = i
        elif ev.type == pygame.KEYDOWN:
            k = keys[self.cursor]
            self.cursor = _moved(ev, self.cursor, len(keys))
            if ev.key in (pygame.K_LEFT, pygame.K_RIGHT):
                v = self.values.get(k, 50)
                v += self.step if ev.key == pygame.K_RIGHT else -self.step
                self.values[k] = max(0, min(100, v))
            elif ev.key in (pygame.K_RETURN, pygame.K_KP_ENTER) and len(self.values) == len(keys):
                self.value = dict(self.values)
                return True
            return _skipped(ev, self)
        return False

    def draw(self, surface) -> None:
        w, h, big, mid, small = _heading(surface, self.title, 0.08)
        for i, ((key, name, question, lo, hi), bar) in enumerate(
                zip(self.scales, self._bars(surface.get_size()))):
            color = COLORS["setpoint"] if i == self.cursor else COLORS["white"]
            r = text(surface, name + ":", (bar.left, bar.top - small * 0.45), small, color,
                     anchor="bottomleft", bold=True)
            text(surface, question, (r.right + small * 0.5, bar.top - small * 0.45), small,
                 COLORS["dim"], anchor="bottomleft")
            pygame.draw.rect(surface, COLORS["panel"], bar)
            for t in range(0, 101, self.step):
                x = bar.left + bar.w * t / 100
                tall = t % 50 == 0
                pygame.draw.line(surface, COLORS["dim"], (x, bar.top - (8 if tall else 4)),
                                 (x, bar.bottom), 2 if tall else 1)
            text(surface, lo, (bar.left, bar.bottom + small * 0.7), max(18, int(small * 0.8)),
                 COLORS["dim"], anchor="midleft")
            text(surface, hi, (bar.right, bar.bottom + small * 0.7), max(18, int(small * 0.8)),
                 COLORS["dim"], anchor="midright")
            if key in self.values:
                x = bar.left + bar.w * self.values[key] / 100
                pygame.draw.rect(surface, COLORS["setpoint"],
                                 pygame.Rect(int(x - 6), bar.top - 10, 12, bar.h + 20))
        done = len(self.values)
        _footer(surface, f"click each scale (or UP/DOWN, LEFT/RIGHT)  -  {done} of "
                f"{len(self.scales)} set  -  ENTER when all are set"
                + ("  -  S: skip" if self.skippable else ""))
