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

__all__ = ["pyplot", "save_figure", "FIGURE_FORMATS", "set_figure_output", "page_figure",
           "forget_inherited_figures"]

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

_PAGE_FIGURES: dict = {}
"""Report figures kept for reuse in this process: (key, shape) -> (fig, axes, template)."""


def _children(fig) -> tuple[set, set]:
    return set(fig.axes), {id(a) for ax in fig.axes for a in ax.get_children()}


def page_figure(key: str, path, nrows: int = 1, ncols: int = 1, *, figsize, dpi=100,
                margins: dict, sharex=False, sharey=False, gridspec_kw=None, squeeze=True):
    """``(fig, axes)`` for one figure of a report page, laid out with fixed ``margins``
    (``Figure.subplots_adjust`` keywords) instead of a layout pass at every save.

    With a ``path`` (a report being written) the figure of ``key`` and this shape is
    made once per process and reused: the artists the last call drew (lines,
    collections, patches, texts, legends, extra axes) are removed and autoscaling is
    turned back on, so the axes, their ticks and the text metrics are built once -
    most of a figure's cost; the colour cycle starts again (tests/test_report_figures.py
    checks a reused figure draws the pixels of a fresh one). With no path (a notebook) the figure is new every time,
    since the caller keeps it."""
    shape = (key, nrows, ncols, tuple(figsize), dpi, sharex, sharey, repr(gridspec_kw), squeeze)
    if path is not None and shape in _PAGE_FIGURES:
        fig, axes, (kept_axes, kept) = _PAGE_FIGURES[shape]
        _reset(fig, kept_axes, kept)
        return fig, axes
    fig, axes = _FIGURES.subplots(nrows, ncols, figsize=figsize, dpi=dpi, sharex=sharex,
                                  sharey=sharey, gridspec_kw=gridspec_kw, squeeze=squeeze)
    fig.subplots_adjust(**margins)
    fig._shiphandling_fixed_layout = True
    if path is not None:
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        # a canvas of its own: savefig then keeps one renderer, and with it matplotlib's
        # text-metric and mathtext caches (a canvas made per save starts them empty)
        FigureCanvasAgg(fig)
        fig._shiphandling_fast_png = True
        _PAGE_FIGURES[shape] = (fig, axes, _children(fig))
    return fig, axes


def forget_inherited_figures() -> None:
    """In a forked process: drop the kept figures and matplotlib's mathtext cache, whose
    FreeType fonts share file offsets with the parent's (two processes reading one font
    through one descriptor corrupt each other's glyphs); matplotlib clears its own font
    cache at fork."""
    _PAGE_FIGURES.clear()
    from matplotlib.mathtext import MathTextParser

    MathTextParser._parse_cached.cache_clear()


def _reset(fig, kept_axes: set, kept: set) -> None:
    """Back to the template: remove what the last drawing added."""
    for ax in list(fig.axes):
        if ax not in kept_axes:
            ax.remove()
    for t in list(fig.texts) + list(fig.legends):
        t.remove()
    fig._suptitle = None
    for ax in fig.axes:
        for a in list(ax.get_children()):
            if id(a) not in kept:
                a.remove()
        if ax.get_legend() is not None:
            ax.get_legend().remove()
        ax.set_title("")
        ax.set_title("", loc="left")
        ax.set_title("", loc="right")
        ax.set_prop_cycle(None)                 # colours start again from the first
        ax.set_autoscale_on(True)
        ax.relim()
        ax.ignore_existing_data_limits = True


def pyplot() -> _Figures:
    """Figure factory (``subplots``, ``get_cmap``, ``close``) that needs no backend."""
    return _FIGURES


def save_figure(fig, path: Path | None, rect=None):
    """Lay out (inside ``rect`` = (left, bottom, right, top) of the figure, if given) and
    write ``path`` (parents created; PNG, SVG or PDF by its suffix), returning the path;
    with no path, return the figure itself."""
    if fig.get_layout_engine() is None and not getattr(fig, "_shiphandling_fixed_layout", False):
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
    fast = path.suffix == ".png" and getattr(fig, "_shiphandling_fast_png", False)
    # report pages: the same pixels, zlib level 1 (a third of the encoding time; files
    # about 1.5x larger)
    fig.savefig(path, dpi=float(dpi) if dpi else None,
                **({"pil_kwargs": {"compress_level": 1}} if fast else {}))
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
