"""matplotlib set-up shared by every figure: the Agg backend and saving a PNG."""

from __future__ import annotations

from pathlib import Path

__all__ = ["pyplot", "save_figure"]


def pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path, rect=None) -> Path:
    """Lay out (inside ``rect`` = (left, bottom, right, top) of the figure, if given),
    write ``path`` (parents created) and close the figure."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout(rect=rect)
    fig.savefig(path)
    pyplot().close(fig)
    return path
