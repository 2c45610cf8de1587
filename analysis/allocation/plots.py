"""Figures of the allocation study: thrust and angle commands per method (the paper's
Figs. 8-21) and the region division on the six cube faces (Figs. 5-6)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..report.plotting import pyplot, save_figure
from .study import MethodRun

__all__ = ["plot_commands", "plot_regions"]


def plot_commands(run: MethodRun, path: Path | None, title: str):
    fig, ax = pyplot().subplots(2, 1, figsize=(8, 6), dpi=100, sharex=True)
    for i in range(run.thrust.shape[1]):
        ax[0].plot(run.t, run.thrust[:, i], lw=1, label=f"No. {i + 1}")
        ax[1].plot(run.t, run.angle_deg[:, i], ".", ms=1.5, label=f"No. {i + 1}")
    ax[0].set_ylabel("thrust command\n(allocator units)")
    ax[1].set_ylabel("angle command (deg)")
    ax[1].set_ylim(-185, 185)
    ax[1].set_yticks(range(-180, 181, 60))
    ax[1].set_xlabel("time (s)")
    ax[0].legend(fontsize=8, ncol=3)
    ax[0].set_title(f"{title}: J = {run.thrust_cost:.1f}, largest slew demand "
                    f"{run.max_slew_degps():.0f} deg/s", fontsize=10)
    for x in ax:
        x.grid(alpha=0.3)
    return save_figure(fig, path)


def plot_regions(allocator, path: Path | None, title: str, n: int = 201):
    """Region index over each face of max(|X|, |Y|, |N|) = 1 (the paper's Figs. 5-6)."""
    fig, axes = pyplot().subplots(2, 3, figsize=(11, 7), dpi=100)
    g = np.linspace(-1, 1, n)
    A, Bm = np.meshgrid(g, g, indexing="xy")
    names = ("X", "Y", "N")
    cmap = region_colours(allocator.n_regions)
    for f, ax in enumerate(axes.T.ravel()):
        axis, sign = f // 2, (1.0 if f % 2 == 0 else -1.0)
        others = [k for k in range(3) if k != axis]
        taus = np.zeros((n * n, 3))
        taus[:, axis] = sign
        taus[:, others[0]] = A.ravel()
        taus[:, others[1]] = Bm.ravel()
        r = allocator.allocate_batch(taus)["region"].reshape(n, n).astype(float)
        ax.imshow(r, origin="lower", extent=(-1, 1, -1, 1), cmap=cmap, vmin=-0.5,
                  vmax=allocator.n_regions - 0.5, interpolation="nearest")
        ax.contour(g, g, r, levels=np.arange(allocator.n_regions) + 0.5, colors="k", linewidths=0.8)
        ax.set_title(f"{names[axis]} = {sign:+.0f}", fontsize=9)
        ax.set_xlabel(f"{names[others[0]]} (normalised)")
        ax.set_ylabel(f"{names[others[1]]} (normalised)")
    fig.suptitle(f"{title}: {allocator.n_regions} regions (colour = region number)", fontsize=11)
    from matplotlib.patches import Patch

    fig.legend(handles=[Patch(color=cmap(k), label=str(k)) for k in range(allocator.n_regions)],
               loc="center right", title="region", fontsize=8, ncol=1 + allocator.n_regions // 24)
    return save_figure(fig, path, rect=(0, 0, 0.9, 1))


def region_colours(n: int):
    """``n`` distinct colours (tab20, then tab20b and tab20c: 60 before any repeats)."""
    import matplotlib
    from matplotlib.colors import ListedColormap

    base = [c for name in ("tab20", "tab20b", "tab20c") for c in matplotlib.colormaps[name].colors]
    return ListedColormap([base[k % len(base)] for k in range(max(n, 2))])
