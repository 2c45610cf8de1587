"""matplotlib set-up shared by every figure, without pyplot's global state.

Figures are ``matplotlib.figure.Figure`` objects made directly (no backend is selected
and none is switched: a notebook's inline backend stays as it is, and a headless run
needs no display); ``fig.savefig`` picks the canvas for the file type. A plot function
given a path writes the file and returns the path; given none, it returns the Figure
(which a notebook shows inline).
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["pyplot", "save_figure", "FIGURE_FORMATS", "set_figure_output"]

FIGURE_FORMATS = ("png", "svg", "pdf")
"""File types a figure path may end with."""


class _Figures:
    """The part of matplotlib.pyplot the figure functions use, on plain Figures."""

    @staticmethod
    def subplots(nrows: int = 1, ncols: int = 1, *, figsize=None, dpi=None, layout=None,
                 sharex=False, sharey=False, squeeze=True, subplot_kw=None, gridspec_kw=None):
        from matplotlib.figure import Figure

        fig = Figure(figsize=figsize, dpi=dpi, layout=layout)
        axes = fig.subplots(nrows, ncols, sharex=sharex, sharey=sharey, squeeze=squeeze,
                            subplot_kw=subplot_kw, gridspec_kw=gridspec_kw)
        return fig, axes

    @staticmethod
    def get_cmap(name: str, n: int | None = None):
        import matplotlib

        cmap = matplotlib.colormaps[name]
        return cmap if n is None else cmap.resampled(n)

    @staticmethod
    def close(fig) -> None:
        """Nothing to release: these figures are not registered with pyplot."""


_FIGURES = _Figures()


def pyplot() -> _Figures:
    """Figure factory (``subplots``, ``get_cmap``, ``close``) that needs no backend."""
    return _FIGURES


def save_figure(fig, path: Path | None, rect=None):
    """Lay out (inside ``rect`` = (left, bottom, right, top) of the figure, if given) and
    write ``path`` (parents created; PNG, SVG or PDF by its suffix), returning the path;
    with no path, return the figure itself."""
    if fig.get_layout_engine() is None:
        fig.tight_layout(rect=rect)
    if path is None:
        return fig
    path = Path(path)
    suffix = path.suffix.lower().lstrip(".")
    if suffix not in FIGURE_FORMATS:
        raise ValueError(f"figure file {str(path)!r}: give a .png, .svg or .pdf name")
    wanted = os.environ.get(_FORMAT_ENV, "")
    if suffix == "png" and wanted in FIGURE_FORMATS:      # a report asked for another format
        path = path.with_suffix(f".{wanted}")
    dpi = os.environ.get(_DPI_ENV)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=float(dpi) if dpi else None)
    return path


_FORMAT_ENV, _DPI_ENV = "SHIPHANDLING_FIGURE_FORMAT", "SHIPHANDLING_FIGURE_DPI"


def set_figure_output(fmt: str | None = None, dpi: float | None = None) -> None:
    """Report figures in ``fmt`` (png, svg, pdf) at ``dpi`` from now on, in this process
    and the worker processes it starts (an environment setting, so workers inherit it)."""
    if fmt is not None:
        if fmt not in FIGURE_FORMATS:
            raise ValueError(f"--format must be one of {list(FIGURE_FORMATS)}, got {fmt!r}")
        os.environ[_FORMAT_ENV] = fmt
    if dpi is not None:
        if not (50 <= dpi <= 1200):
            raise ValueError(f"--dpi must be between 50 and 1200, got {dpi!r}")
        os.environ[_DPI_ENV] = str(float(dpi))
