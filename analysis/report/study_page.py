"""The study page: ``index.html`` assembling the sections of every kind of trial."""

from __future__ import annotations

import html
from pathlib import Path

from .html import page

__all__ = ["write_study_page"]


def write_study_page(sections: list[str], n_trials: int, folder: Path,
                     title: str = "Study") -> Path:
    """``folder/index.html`` with the trial count, each kind's HTML section and links to
    the participant-model predictions ``study predict`` wrote under ``folder/prediction``."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    body = f"<p>{n_trials} trials</p>" + "".join(sections) + _predictions(folder)
    path = folder / "index.html"
    path.write_text(page(title, body), encoding="utf-8")
    return path


def _predictions(folder: Path) -> str:
    pages = sorted((folder / "prediction").glob("*/index.html"))
    if not pages:
        return ""
    links = "".join(f"<li><a href='prediction/{p.parent.name}/index.html'>{html.escape(p.parent.name)}"
                    "</a></li>" for p in pages)
    return ("<h2>Participant models predicted on other ships</h2><p>Pages of <code>study "
            "predict</code>, each with its leave-one-ship-out cross-validation "
            f"(docs/prediction.md):</p><ul>{links}</ul>")
