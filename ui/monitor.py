"""The experimenter's live monitor: follows the trial being written in a study folder
(experiments.follow; from another process or machine that sees the folder) and shows
its traces, running score, events, time left and notes; when the trial completes, its
analysis and the study so far. It only reads the trial's log files; notes typed here
(Enter saves) go to the notes file beside the trial (experiments.notes).

Keys: type a note and press Enter; Backspace edits; Esc clears the line (twice: quits).
``render_png`` draws the current view to a PNG without a window (headless checks).
"""

from __future__ import annotations

import math
import os
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pygame

from shiphandling.experiments import kinds
from shiphandling.experiments.follow import Followed, StudyFollower
from shiphandling.experiments.notes import MAX_NOTE_CHARS, add_note

from .drawing.instruments import COLORS, text
from .window import open_window

__all__ = ["Monitor", "run_monitor", "render_png", "WINDOW_S"]

WINDOW_S = 120.0
"""Seconds of trace shown."""
POLL_S = 0.5
TRACE_COLORS = ((0, 200, 230), (250, 200, 40), (30, 170, 70))


def _fmt(v, unit: str = "", fmt: str = ".3g") -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{format(v, fmt)} {unit}".rstrip() if isinstance(v, (int, float)) else str(v)


def _mmss(t: float) -> str:
    if not math.isfinite(t):
        return "-"
    return f"{int(t // 60)}:{int(t % 60):02d}"


class Monitor:
    """One monitor window (or off-screen surface) on one study folder."""

    def __init__(self, study_dir: Path, surface: pygame.Surface, clock=time.monotonic):
        pygame.font.init()
        self.follower = StudyFollower(study_dir)
        self.surface = surface
        self.clock = clock
        self.typed = ""
        self.message = ""
        self.current: Followed | None = None
        self.study_rows: list[dict] = []
        self._polled = -math.inf
        self._escapes = 0
        self.quit = False

    # ------------------------------------------------------------------ input
    def handle(self, ev) -> None:
        if ev.type == pygame.QUIT:
            self.quit = True
        if ev.type != pygame.KEYDOWN:
            return
        if ev.key == pygame.K_ESCAPE:
            self._escapes += 1
            self.quit = self._escapes >= 2 and not self.typed
            self.typed = ""
            return
        self._escapes = 0
        if ev.key in (pygame.K_RETURN, pygame.K_KP_ENTER):
            self.save_note()
        elif ev.key == pygame.K_BACKSPACE:
            self.typed = self.typed[:-1]
        elif ev.unicode and ev.unicode.isprintable() and len(self.typed) < MAX_NOTE_CHARS:
            self.typed += ev.unicode

    def save_note(self) -> None:
        if not self.typed.strip():
            return
        self.poll(force=True)
        if self.current is None:
            self.message = "no trial to note yet"
            return
        try:
            note = add_note(self.current.folder, self.typed, self.current.t_s)
        except (ValueError, OSError) as exc:
            self.message = f"note not saved: {exc}"
            return
        self.message = f"note saved at {_mmss(note['t_s'])} ({note['t_s']:.1f} s)"
        self.typed = ""
        self.current.notes.append(note)

    # ----------------------------------------------------------------- update
    def poll(self, force: bool = False) -> None:
        now = self.clock()
        if not force and now - self._polled < POLL_S:
            return
        self._polled = now
        before = self.current.status if self.current else None
        self.current = self.follower.poll()
        if self.current is not None and (self.current.status != before or force
                                         or not self.study_rows):
            self.study_rows = self.follower.study_so_far()

    def step(self) -> None:
        for ev in pygame.event.get():
            self.handle(ev)
        self.poll()
        self.draw()

    # ------------------------------------------------------------------- draw
    def draw(self) -> pygame.Surface:
        s = self.surface
        W, H = s.get_size()
        s.fill(COLORS["bg"])
        size = max(14, H // 40)
        cur = self.current
        if cur is None:
            msg = self.follower.error or "waiting for a trial..."
            lines = textwrap.wrap(msg, width=max(20, int(W / (size * 0.75))))[:8]
            for k, line in enumerate(lines):
                text(s, line, (W / 2, H / 2 + (k - len(lines) / 2) * size * 1.6), int(size * 1.3),
                     COLORS["dim"])
            self._note_line(s, W, H, size)
            return s
        kind = kinds.get(cur.kind)
        status_color = {"complete": COLORS["stbd"], "running": COLORS["setpoint"]}.get(
            cur.status, COLORS["alert"])
        text(s, f"{cur.key}", (16, 12), int(size * 1.4), anchor="topleft", bold=True)
        text(s, cur.status.upper(), (W - 16, 12), int(size * 1.4), status_color, anchor="topright",
             bold=True)
        spec = cur.meta.get("spec", {})
        what = spec.get("ship", {}).get("name") or spec.get("vessel", {}).get("name", "")
        sea = spec.get("sea", {}).get("name") or spec.get("weather", {}).get("name", "")
        text(s, f"{kind.label}: {what} in '{sea}'   t = {_mmss(cur.t_s)} of "
                f"{_mmss(cur.duration_s)}   time left {_mmss(cur.time_left_s)}",
             (16, 16 + size * 1.6), size, COLORS["dim"], anchor="topleft")
        top = int(24 + size * 3)
        left_w = int(W * 0.64)
        n = max(1, len(kind.monitor_channels))
        panel_h = (H - top - 3 * size - 16) // n
        for i, (title, cols) in enumerate(kind.monitor_channels):
            self._trace(s, pygame.Rect(16, top + i * panel_h, left_w - 24, panel_h - 10), cur,
                        title, cols, size)
        self._side(s, pygame.Rect(left_w + 8, top, W - left_w - 24, H - top - 3 * size - 16),
                   cur, kind, size)
        self._note_line(s, W, H, size)
        return s

    def _trace(self, s, rect, cur: Followed, title, cols, size) -> None:
        pygame.draw.rect(s, COLORS["panel"], rect, border_radius=6)
        f = cur.frame
        t1 = max(cur.t_s, WINDOW_S)
        t0 = t1 - WINDOW_S
        part = f[f["t_s"] >= t0] if len(f) else f
        ys = [part[c].to_numpy(float) for c in cols if c in part]
        finite = np.concatenate([y[np.isfinite(y)] for y in ys]) if ys else np.array([])
        lim = max(1.0, float(np.max(np.abs(finite))) * 1.1) if finite.size else 1.0
        inner = rect.inflate(-70, -2 * size - 8)
        inner.top = rect.top + size + 8
        x_of = lambda t: inner.left + (t - t0) / WINDOW_S * inner.width  # noqa: E731
        y_of = lambda y: inner.centery - y / lim * inner.height / 2  # noqa: E731
        if cur.run_in_s > t0:
            pygame.draw.rect(s, (45, 50, 62), pygame.Rect(inner.left, inner.top,
                             max(0, x_of(min(cur.run_in_s, t1)) - inner.left), inner.height))
        pygame.draw.line(s, COLORS["dim"], (inner.left, inner.centery), (inner.right, inner.centery))
        text(s, f"+{lim:.3g}", (inner.left - 6, inner.top), size, COLORS["dim"], anchor="midright")
        text(s, f"-{lim:.3g}", (inner.left - 6, inner.bottom), size, COLORS["dim"], anchor="midright")
        text(s, title, (rect.left + 10, rect.top + 6), size, anchor="topleft", bold=True)
        for k, c in enumerate(cols):
            text(s, c, (rect.right - 10 - 190 * (len(cols) - 1 - k), rect.top + 6), size,
                 TRACE_COLORS[k % 3], anchor="topright")
        for tx in range(int(math.ceil(t0 / 30)) * 30, int(t1) + 1, 30):
            x = x_of(tx)
            pygame.draw.line(s, (60, 66, 80), (x, inner.top), (x, inner.bottom))
            text(s, _mmss(tx), (x, inner.bottom + 4), size, COLORS["dim"], anchor="midtop")
        t = part["t_s"].to_numpy(float) if len(part) else np.array([])
        for k, y in enumerate(ys):
            ok = np.isfinite(y)
            if ok.sum() >= 2:
                step = max(1, int(ok.sum() // (inner.width * 2)))
                pts = [(x_of(a), y_of(b)) for a, b in zip(t[ok][::step], y[ok][::step])]
                pygame.draw.lines(s, TRACE_COLORS[k % 3], False, pts, 2)
        for note in cur.notes:
            if t0 <= note["t_s"] <= t1:
                x = x_of(note["t_s"])
                pygame.draw.line(s, COLORS["alert"], (x, inner.top), (x, inner.bottom), 1)
        for et, token in cur.events():
            if t0 <= et <= t1:
                pygame.draw.line(s, COLORS["port"], (x_of(et), inner.top), (x_of(et), inner.top + 12), 3)

    def _side(self, s, rect, cur: Followed, kind, size) -> None:
        pygame.draw.rect(s, COLORS["panel"], rect, border_radius=6)
        x, y = rect.left + 12, rect.top + 8
        line = int(size * 1.25)

        def row(label, value="", color=COLORS["white"], bold=False):
            nonlocal y
            text(s, label, (x, y), size, color, anchor="topleft", bold=bold)
            if value:
                text(s, value, (rect.right - 12, y), size, color, anchor="topright", bold=bold)
            y += line

        if kind.monitor_score:
            label, col = kind.monitor_score
            when = "" if cur.status == "complete" else ", so far"
            row(f"{label}{when}", _fmt(cur.running_rms(col), "", ".3f"), bold=True)
        if cur.analysis is not None:
            y += line // 2
            row("trial analysis", bold=True, color=COLORS["stbd"])
            if "error" in cur.analysis:
                row(cur.analysis["error"][:60], color=COLORS["alert"])
            for label, field, unit in kind.monitor_summary:
                row(f"  {label}", _fmt(cur.analysis.get(field), unit))
            flags = cur.analysis.get("flags") or []
            if flags:
                row(f"  flags: {', '.join(flags)}"[:64], color=COLORS["alert"])
        y += line // 2
        row("events", bold=True)
        events = cur.events()
        for et, token in events[-6:]:
            row(f"  {_mmss(et)}  {token}", color=COLORS["dim"])
        if not events:
            row("  none", color=COLORS["dim"])
        y += line // 2
        row("experimenter notes", bold=True)
        for note in cur.notes[-5:]:
            row(f"  {_mmss(note['t_s'])}  {note['text'][:42]}", color=COLORS["alert"])
        if not cur.notes:
            row("  none (type below, Enter saves)", color=COLORS["dim"])
        if self.study_rows and y < rect.bottom - 3 * line:
            y += line // 2
            row(f"study so far ({len(self.study_rows)} complete)", bold=True)
            score = kind.score_name
            for r in self.study_rows[-max(1, (rect.bottom - y) // line - 1):]:
                extra = "".join(f"  {lab} {_fmt(r.get(k), '', '.2f')}"
                                for lab, k in (("wc", "crossover_rad_s"), ("PM", "phase_margin_deg"))
                                if r.get(k) is not None)
                row(f"  {str(r.get('key'))[-30:]}", f"{_fmt(r.get(score), '', '.3f')}{extra}",
                    color=COLORS["dim"])

    def _note_line(self, s, W, H, size) -> None:
        box = pygame.Rect(16, H - 2 * size - 16, W - 32, 2 * size + 4)
        pygame.draw.rect(s, COLORS["panel"], box, border_radius=6)
        at = f" at {_mmss(self.current.t_s)}" if self.current else ""
        prompt = f"note{at} (Enter saves): {self.typed}"
        if int(self.clock() * 2) % 2 == 0:
            prompt += "_"
        text(s, prompt, (box.left + 10, box.centery), size, anchor="midleft")
        if self.message:
            text(s, self.message, (box.right - 10, box.centery), size, COLORS["dim"],
                 anchor="midright")


def run_monitor(study_dir: Path, size=(1280, 800), display: int = 0, fullscreen: bool = False,
                fps: float = 30.0) -> None:
    """Open the monitor window and run it until Esc Esc or the window is closed."""
    screen, note = open_window(size, fullscreen, display,
                               f"Experimenter monitor - {Path(study_dir).name}")
    if note:
        print(note, file=sys.stderr)
    pygame.font.init()
    pygame.key.set_repeat(400, 40)
    mon = Monitor(study_dir, screen)
    clock = pygame.time.Clock()
    try:
        while not mon.quit:
            mon.surface = pygame.display.get_surface()
            mon.step()
            pygame.display.flip()
            clock.tick(fps)
    finally:
        pygame.quit()


def render_png(study_dir: Path, path: Path, size=(1280, 800)) -> Path:
    """Draw the monitor's current view of ``study_dir`` to ``path`` without a window."""
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    pygame.display.init()
    pygame.font.init()
    surface = pygame.Surface(size)
    mon = Monitor(study_dir, surface)
    mon.poll(force=True)
    mon.draw()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    pygame.image.save(surface, str(path))
    return path
