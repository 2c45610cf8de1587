"""The study page: ``index.html`` assembling the sections of every kind of trial."""

from __future__ import annotations

from pathlib import Path

from .html import page

__all__ = ["write_study_page"]


def write_study_page(sections: list[str], n_trials: int, folder: Path,
                     title: str = "Study") -> Path:
    """``folder/index.html`` with the trial count and each kind's HTML section."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    body = f"<p>{n_trials} trials</p>" + "".join(sections)
    path = folder / "index.html"
    path.write_text(page(title, body), encoding="utf-8")
    return path
