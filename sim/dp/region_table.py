"""Point location of the explicit allocator by a precomputed table on the unit cube.

The critical regions of the explicit solution are polyhedral cones through the origin
(sim.dp.allocation), so the region of tau depends on its direction only; Ioki and
Kajiwara therefore draw them on the six faces of the cube max(|X|, |Y|, |N|) = 1 (24).
This table does the same offline: each face is cut into G x G square cells, and a cell
is given the one region that contains all four of its corners. The face's intersection
with a cone is convex, so a cell whose corners all lie in a region lies in it entirely:
every tau projecting into that cell is in that region, exactly, with no test online.
Cells on a boundary, and those where no region holds (sectors that admit no
allocation), are marked -1, and their taus are located the long way (every region's
rows), as before. At G = 128 about 97 % of directions fall in a resolved cell on
Table 1's layout.

Online, tau goes to face f = (axis of its largest |component|, its sign) and cell
(floor((u / m + 1) G / 2), floor((v / m + 1) G / 2)) where m is that largest |component|
and (u, v) the two others in axis order.
"""

from __future__ import annotations

import numpy as np

__all__ = ["RegionTable", "GRID"]

GRID = 128
"""Cells per face edge."""

_OTHERS = ((1, 2), (0, 2), (0, 1))
"""The face coordinates (u, v) of each axis (face 2 axis + 1 is its negative side)."""


class RegionTable:
    """The (6, G, G) table of module docstring, built from the regions' rows.

    Parameters
    ----------
    H : list of (rows, 3) arrays
        Region inequalities H_r tau <= 0.
    grid : int
        Cells per face edge.
    """

    def __init__(self, H, grid: int = GRID):
        self.grid = int(grid)
        g = self.grid
        edge = np.linspace(-1.0, 1.0, g + 1)
        cu, cv = np.meshgrid(edge, edge, indexing="ij")           # corners (g+1, g+1)
        table = np.full((6, g, g), -1, dtype=np.int16)
        for axis, (iu, iv) in enumerate(_OTHERS):
            for s, sign in enumerate((1.0, -1.0)):
                p = np.zeros((g + 1, g + 1, 3))
                p[..., axis], p[..., iu], p[..., iv] = sign, cu, cv
                inside = np.stack([np.max(p @ np.asarray(h, float).T, axis=-1) <= 0.0
                                   if len(h) else np.ones(cu.shape, bool) for h in H])
                cell = (inside[:, :-1, :-1] & inside[:, 1:, :-1] & inside[:, :-1, 1:]
                        & inside[:, 1:, 1:])                         # (R, g, g)
                n_holding = cell.sum(axis=0)
                face = table[2 * axis + s]
                face[n_holding >= 1] = np.argmax(cell, axis=0)[n_holding >= 1]
        self.table = table
        self._flat = table.ravel()
        self.cells = tuple(tuple(tuple(int(v) for v in row) for row in f) for f in table)
        """The table as nested tuples, for lookups on plain floats (sim.dp.float_law)."""

    @property
    def resolved_fraction(self) -> float:
        """Share of cells (of each face's area) that name their region."""
        return float(np.mean(self.table >= 0))

    def lookup_batch(self, t: np.ndarray) -> np.ndarray:
        """Regions (int16) of the rows of t (N, 3) from their cells; -1 where unresolved (or
        tau = 0). The same face and cell as the scalar lookup of sim.dp.float_law,
        elementwise on contiguous columns."""
        x, y, n = (np.ascontiguousarray(t[:, i]) for i in range(3))
        ax, ay, an = np.abs(x), np.abs(y), np.abs(n)
        on_x = (ax >= ay) & (ax >= an)
        on_y = ~on_x & (ay >= an)
        m = np.where(on_x, ax, np.where(on_y, ay, an))
        s = np.where(on_x, x, np.where(on_y, y, n))
        u = np.where(on_x, y, x)
        v = np.where(on_x | on_y, n, y)
        face = np.where(on_x, 0, np.where(on_y, 2, 4)) + (s < 0)
        g, h = self.grid, 0.5 * self.grid
        ok = m > 0.0
        with np.errstate(divide="ignore", invalid="ignore"):
            k = np.where(ok, h / m, 0.0)
        i = np.clip(u * k + h, 0, g - 1).astype(np.intp)
        j = np.clip(v * k + h, 0, g - 1).astype(np.intp)
        out = self._flat[(face * g + i) * g + j]
        out[~ok] = -1
        return out
