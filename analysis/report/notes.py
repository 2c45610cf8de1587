"""Experimenter notes (experiments.notes) on the reports: marked on the time histories
and listed on the trial page."""

from __future__ import annotations

import html

__all__ = ["mark_notes", "notes_html", "note_time"]


def note_time(t_s: float) -> str:
    return f"{int(t_s // 60)}:{int(t_s % 60):02d}"


def mark_notes(axes, notes: list[dict]) -> None:
    """A dashed red line per note on every axis, the note's text above the first."""
    for n in notes:
        for ax in axes:
            ax.axvline(n["t_s"], color="tab:red", ls="--", lw=0.9, zorder=3)
        axes[0].annotate(f"{note_time(n['t_s'])} {n['text'][:40]}", (n["t_s"], 1.0),
                         xycoords=("data", "axes fraction"), xytext=(2, 2),
                         textcoords="offset points", fontsize=7, color="tab:red", va="bottom")


def notes_html(notes: list[dict]) -> str:
    """The page's "experimenter notes" section ('' when there are none)."""
    if not notes:
        return ""
    items = "".join(f"<li>{note_time(n['t_s'])} ({n['t_s']:.1f} s; {html.escape(str(n.get('wall_utc', '')))}"
                    f"): {html.escape(n['text'])}</li>" for n in notes)
    return f"<h2>experimenter notes</h2><ul class='enotes'>{items}</ul>"
