"""The explicit allocation law evaluated on plain Python floats, for one tau at a time.

The explicit solution (Ioki & Kajiwara; sim.dp.allocation.ExplicitAllocator) is a
point location over polyhedral cones H_r tau <= 0 followed by a linear law
T_ex = M_r tau. On one 3-vector, numpy spends far longer dispatching than computing
(about 20 calls of ~0.3-1 us each), so this module keeps the same tables as tuples of
floats and evaluates them with plain arithmetic:

- point location: the precomputed table on the unit cube (sim.dp.region_table) names
  the region of most directions outright; for the rest (cells on a boundary) the
  regions are tried in turn, the one found last first, each rejected at its first row
  above the tolerance;
- the law: 2n dot products of length 3, unrolled;
- thrust and direction of each thruster: ``hypot`` and ``atan2`` of its local force
  plus its centre direction, wrapped to (-180, 180] deg.

The evaluation is generated once per number of thrusters (:func:`_evaluator`) as one
straight-line function, because a Python loop over six rows costs more than the
arithmetic in it. The region accepted is one whose every row is within the tolerance,
the same test as the batched path's; where tau lies on a boundary both neighbours'
laws agree (the solution is continuous), so results equal the batched path and the QP
to rounding (``tests/test_allocation.py``). Commands no region holds fall back to the
least-violation QP, as in every allocator.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

__all__ = ["FloatAllocation", "FloatLaw"]


class FloatAllocation(NamedTuple):
    """One tau's allocation in plain floats: T_ex (2n), thrusts and force directions
    (deg, -180..180] per thruster, feasibility and the region (-1: none)."""

    T_ex: tuple
    thrust: tuple
    angle_deg: tuple
    feasible: bool
    region: int


_IDLE = 1e-12
"""A thrust at or below this is idle: its direction is the thruster's centre."""


@lru_cache(maxsize=None)
def _evaluator(n_thrusters: int):
    """``evaluate(x, y, n, law, centers, idle, region) -> FloatAllocation`` for
    ``n_thrusters``: ``law`` the 6 n coefficients of M_r row by row, ``centers`` the
    centre directions wrapped to (-pi, pi], ``idle`` those in degrees."""
    m = 2 * n_thrusters
    coef = ", ".join(f"a{i}, b{i}, c{i}" for i in range(m))
    lines = ["def evaluate(x, y, n, law, centers, idle, region):",
             f"    {coef}, = law",
             f"    {', '.join(f'c_{i}' for i in range(n_thrusters))}, = centers"]
    lines += [f"    t{i} = a{i} * x + b{i} * y + c{i} * n" for i in range(m)]
    for i in range(n_thrusters):
        tx, ty = f"t{2 * i}", f"t{2 * i + 1}"
        lines += [f"    f{i} = hypot({tx}, {ty})",
                  f"    if f{i} > {_IDLE!r}:",
                  f"        q = c_{i} + atan2({ty}, {tx})",
                  f"        d{i} = (q - TWO_PI if q > PI else q + TWO_PI if q <= -PI else q)"
                  f" * R2D",
                  "    else:",
                  f"        d{i} = idle[{i}]"]
    lines.append(f"    return new(FloatAllocation, (({', '.join(f't{i}' for i in range(m))},), "
                 f"({', '.join(f'f{i}' for i in range(n_thrusters))},), "
                 f"({', '.join(f'd{i}' for i in range(n_thrusters))},), True, region))")
    scope = {"new": tuple.__new__, "FloatAllocation": FloatAllocation,"hypot": math.hypot, "atan2": math.atan2, "PI": math.pi, "TWO_PI": 2 * math.pi,
             "R2D": 180.0 / math.pi}
    exec(compile("\n".join(lines), f"<float_law n={n_thrusters}>", "exec"), scope)
    return scope["evaluate"]


def _wrap(a: float) -> float:
    """An angle in (-pi, pi]."""
    a = math.remainder(a, 2 * math.pi)
    return math.pi if a == -math.pi else a


class FloatLaw:
    """Tables of one explicit allocator as tuples (module docstring).

    Parameters
    ----------
    H : list of (rows, 3) arrays
        Region inequalities, normalised rows (H_r tau <= 0).
    M : (R, 2n, 3) array
        The linear laws.
    table : sim.dp.region_table.RegionTable
        The point-location table of the same regions.
    centers : sequence of float
        Each thruster's centre direction (rad).
    tol : float
        Feasibility tolerance of a row, relative to max(1, |tau|_inf).
    fallback : callable
        ``fallback(x, y, n) -> T_ex`` (a sequence) where no region holds tau.
    """

    def __init__(self, H, M, table, centers, tol: float, fallback):
        self._rows = tuple(tuple(tuple(float(v) for v in row) for row in h) for h in H)
        self._laws = tuple(tuple(float(v) for row in m for v in row) for m in M)
        self._centers = tuple(_wrap(float(c)) for c in centers)
        self._idle = tuple(math.degrees(c) for c in self._centers)
        self._evaluate = _evaluator(len(self._centers))
        self._tol = float(tol)
        self._fallback = fallback
        self._order = list(range(len(self._rows)))
        self._cells = table.cells
        self._half = 0.5 * table.grid
        self._last = table.grid - 1

    def region_of(self, x: float, y: float, n: float) -> int:
        """Index of a region holding (x, y, n), or -1: from the table's cell, else by
        search (:meth:`_search`)."""
        ax, ay, an = abs(x), abs(y), abs(n)
        if ax >= ay and ax >= an:
            m, f, u, v = ax, (0 if x > 0 else 1), y, n
        elif ay >= an:
            m, f, u, v = ay, (2 if y > 0 else 3), x, n
        else:
            m, f, u, v = an, (4 if n > 0 else 5), x, y
        if m > 0.0:
            h = self._half
            k = h / m
            i, j = int(u * k + h), int(v * k + h)
            r = self._cells[f][i if i < self._last else self._last][
                j if j < self._last else self._last]
            if r >= 0:
                return r
        return self._search(x, y, n)

    def _search(self, x: float, y: float, n: float) -> int:
        """The first region whose every row holds tau within the tolerance, or -1; the
        region found moves to the front of the search order."""
        lim = self._tol * max(1.0, abs(x), abs(y), abs(n))
        rows = self._rows
        order = self._order
        for i, r in enumerate(order):
            for a, b, c in rows[r]:
                if a * x + b * y + c * n > lim:
                    break
            else:
                if i:
                    order.insert(0, order.pop(i))
                return r
        return -1

    def allocate(self, x: float, y: float, n: float) -> FloatAllocation:
        """The allocation of tau = (x, y, n), finite floats (not checked here)."""
        r = self.region_of(x, y, n)
        if r < 0:
            return self._irregular([float(v) for v in self._fallback(x, y, n)],
                                   not (x or y or n))
        return self._evaluate(x, y, n, self._laws[r], self._centers, self._idle, r)

    def _irregular(self, T: list, feasible: bool) -> FloatAllocation:
        """Thrusts and directions of a T_ex that no law gave (the fallback)."""
        thrust, angle = [], []
        for i, c in enumerate(self._centers):
            tx, ty = T[2 * i], T[2 * i + 1]
            f = math.hypot(tx, ty)
            thrust.append(f)
            angle.append(math.degrees(_wrap(c + math.atan2(ty, tx))) if f > _IDLE
                         else self._idle[i])
        return FloatAllocation(tuple(T), tuple(thrust), tuple(angle), feasible, -1)
