"""Thrust allocation for azimuth thrusters with sector constraints (Ioki & Kajiwara).

Three allocators share ``allocate(tau) -> Allocation`` (and ``allocate_batch``):

- :class:`ConventionalAllocator` - unconstrained minimum norm, c = 0 ((4), (5));
- :class:`QPAllocator` - min ||c||^2 s.t. B c <= D tau (10)-(11), solved online with
  quadprog (Goldfarb-Idnani dual active set: exact on these small dense strictly convex
  problems, so it can serve as the 1e-9 reference; chosen over OSQP, whose ADMM
  iterates stop at a tolerance);
- :class:`ExplicitAllocator` - the paper's method: c(tau) piecewise linear over finitely
  many convex regions, computed offline and evaluated online by point location and a
  linear map, for one tau or a batch; :meth:`ExplicitAllocator.allocate_floats` is
  the same law on plain floats (sim.dp.float_law), the fastest way to allocate one tau.

The constraints are homogeneous in T_ex, so each region is a polyhedral cone through
the origin and each law is linear, c = K_r tau: this is why the paper may work on the
six faces of the cube max(|X|, |Y|, |N|) = 1 (24). Offline construction here: the
critical regions of the multiparametric QP (Bemporad et al.; the paper's basis
selection (19)-(22)) enumerated over candidate active sets S (at most dim c rows,
linearly independent): c = B_S^T (B_S B_S^T)^-1 D_S tau, multipliers
lambda_S = -(B_S B_S^T)^-1 D_S tau >= 0 and primal feasibility of the other rows; a
region is kept when it has an interior point inside the unit cube (an LP, scipy).

Where no allocation satisfies the sectors (possible for narrow sectors, e.g.
theta_max = 0), every allocator returns the least-violation allocation, flagged
``feasible = False``: it minimises ||A_ex T_ex - tau||^2 (+ 1e-9 ||T_ex||^2) inside the
sectors. tau = 0 gives T_ex = 0.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from .float_law import FloatAllocation, FloatLaw
from .region_table import RegionTable
from .thrusters import LayoutError, ThrusterLayout

__all__ = ["Allocation", "ConventionalAllocator", "QPAllocator", "ExplicitAllocator",
           "make_allocator", "ALLOCATORS", "AllocationError", "least_violation",
           "check_allocator"]

ALLOCATORS = ("conventional", "qp", "explicit")
_FEAS_TOL = 1e-9


class AllocationError(ValueError):
    """A force command or allocator choice is invalid."""


def check_allocator(method) -> str:
    """An allocator name of :data:`ALLOCATORS`, or AllocationError naming the known ones
    (the one place the rule lives)."""
    if method not in ALLOCATORS:
        raise AllocationError(f"allocator must be one of {list(ALLOCATORS)}, got {method!r}")
    return method


@dataclass(frozen=True)
class Allocation:
    """Result for one tau: thrusts, force directions (deg, -180..180], T_ex, feasibility."""

    tau: np.ndarray
    thrust: np.ndarray
    angle_deg: np.ndarray
    T_ex: np.ndarray
    feasible: bool

    def to_dict(self) -> dict:
        return {"tau": self.tau.tolist(), "thrust": self.thrust.tolist(),
                "angle_deg": self.angle_deg.tolist(), "T_ex": self.T_ex.tolist(),
                "feasible": bool(self.feasible)}


def _check_tau(tau) -> np.ndarray:
    t = np.asarray(tau, float)
    if t.shape[-1:] != (3,):
        raise AllocationError(f"tau must be (X, Y, N) triples, got shape {t.shape}")
    if not np.all(np.isfinite(t)):
        raise AllocationError(f"tau must be finite, got {np.asarray(tau).tolist()}")
    return t


def least_violation(layout: ThrusterLayout, tau: np.ndarray) -> np.ndarray:
    """T_ex inside every sector closest to producing tau (see the module docstring)."""
    import quadprog

    A = layout.A
    n2 = A.shape[1]
    G = A.T @ A + 1e-9 * np.eye(n2)
    x = quadprog.solve_qp(G, A.T @ tau, -layout.G.T, np.zeros(layout.G.shape[0]), 0)[0]
    return x


class _Base:
    name = ""

    def __init__(self, layout: ThrusterLayout):
        self.layout = layout

    def _result(self, tau, T_ex, feasible) -> Allocation:
        thrust, angle = self.layout.thrust_and_angle(T_ex)
        return Allocation(tau, thrust, angle, T_ex, bool(feasible))

    def allocate(self, tau) -> Allocation:
        t = _check_tau(tau)
        T, ok = self._solve(t)
        return self._result(t, T, ok)

    def allocate_batch(self, taus) -> dict:
        """Vectorised where the method allows; returns arrays thrust (N, n),
        angle_deg (N, n), T_ex (N, 2n), feasible (N,)."""
        t = _check_tau(np.atleast_2d(taus))
        T = np.empty((t.shape[0], 2 * self.layout.n))
        ok = np.empty(t.shape[0], bool)
        for i, row in enumerate(t):
            T[i], ok[i] = self._solve(row)
        thrust, angle = self.layout.thrust_and_angle(T)
        return {"thrust": thrust, "angle_deg": angle, "T_ex": T, "feasible": ok}


class ConventionalAllocator(_Base):
    """c = 0: the least-norm allocation without sectors (the paper's 'conventional')."""

    name = "conventional"

    def _solve(self, tau):
        return self.layout.A_pinv @ tau, True

    def allocate_batch(self, taus) -> dict:
        t = _check_tau(np.atleast_2d(taus))
        T = t @ self.layout.A_pinv.T
        thrust, angle = self.layout.thrust_and_angle(T)
        return {"thrust": thrust, "angle_deg": angle, "T_ex": T,
                "feasible": np.ones(t.shape[0], bool)}


class QPAllocator(_Base):
    """Online QP (10)-(11) in the null-space coordinates c, by quadprog."""

    name = "qp"

    def __init__(self, layout: ThrusterLayout):
        super().__init__(layout)
        m = layout.B.shape[1]
        self._I = np.eye(m)
        self._zero = np.zeros(m)
        self._C = np.ascontiguousarray(-layout.B.T)
        self._D = layout.D
        self._V2 = layout.svd[3]
        self._Ap = layout.A_pinv

    def solve_c(self, tau):
        """(c, multipliers, active rows) or None when the sectors cannot be met."""
        import quadprog

        try:
            c, _, _, _, lam, act = quadprog.solve_qp(self._I, self._zero, self._C, -self._D @ tau, 0)
        except ValueError:
            return None
        return c, lam, act

    def _solve(self, tau):
        if not np.any(tau):
            return np.zeros(2 * self.layout.n), True
        sol = self.solve_c(tau)
        if sol is None:
            return least_violation(self.layout, tau), False
        return self._Ap @ tau + self._V2 @ sol[0], True


class ExplicitAllocator(_Base):
    """Piecewise-linear explicit solution: regions H_r tau <= 0, laws T_ex = M_r tau.

    Build with :meth:`build` (offline; shipdata.dp stores and reloads the regions).
    Online, the region of tau comes from a precomputed table on the unit cube
    (sim.dp.region_table) or, for directions on a region boundary, from every region's
    rows; the law is then one 2n x 3 product. :meth:`allocate` returns numpy arrays
    (what the DP plant logs), :meth:`allocate_floats` plain floats, and
    :meth:`allocate_batch` arrays over many taus.
    """

    name = "explicit"

    def __init__(self, layout: ThrusterLayout, H: list[np.ndarray], M: np.ndarray,
                 active: list[tuple[int, ...]]):
        super().__init__(layout)
        self.H = [np.asarray(h, float) for h in H]
        self.M = np.asarray(M, float)                       # (R, 2n, 3)
        self.active = [tuple(a) for a in active]
        self._H_all = np.vstack([h if h.size else np.zeros((1, 3)) for h in self.H])
        sizes = [max(len(h), 1) for h in self.H]
        self._starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.intp)
        centers = [t.center for t in layout.thrusters]
        self._rot = np.array([[math.cos(c), math.sin(c)] for c in centers])
        self._idle_deg = np.degrees(np.arctan2(np.sin(centers), np.cos(centers)))

    @cached_property
    def table(self) -> RegionTable:
        """The point-location table (built on first use: about 0.1 s)."""
        return RegionTable(self.H)

    @cached_property
    def _floats(self) -> FloatLaw:
        layout = self.layout
        return FloatLaw(self.H, self.M, self.table, [t.center for t in layout.thrusters],
                        _FEAS_TOL, lambda x, y, n: least_violation(layout, np.array([x, y, n])))

    @property
    def n_regions(self) -> int:
        return len(self.H)

    # --------------------------------------------------------------- offline
    @classmethod
    def build(cls, layout: ThrusterLayout) -> "ExplicitAllocator":
        """Enumerate the critical regions (module docstring)."""
        if any(t.theta_max <= 1e-12 for t in layout.thrusters):
            raise LayoutError("the explicit allocator needs theta_max > 0 for every thruster "
                              "(theta_max = 0 makes opposite sector rows); use the qp allocator")
        from scipy.optimize import linprog

        B, D = layout.B, layout.D
        ell, m = B.shape
        V2, Ap = layout.svd[3], layout.A_pinv
        H, M, active = [], [], []
        for k in range(0, min(m, ell) + 1):
            for S in itertools.combinations(range(ell), k):
                S = list(S)
                if k:
                    BS = B[S]
                    gram = BS @ BS.T
                    if np.linalg.matrix_rank(gram, tol=1e-10) < k:
                        continue
                    inv = np.linalg.inv(gram)
                    K = BS.T @ inv @ D[S]
                    Lam = -inv @ D[S]
                else:
                    K = np.zeros((m, 3))
                    Lam = np.zeros((0, 3))
                others = [i for i in range(ell) if i not in S]
                rows = np.vstack([-Lam, (B[others] @ K - D[others])]) if ell else np.zeros((0, 3))
                rows = rows[np.linalg.norm(rows, axis=1) > 1e-12]
                if not _has_interior(rows, linprog):
                    continue
                H.append(rows / np.linalg.norm(rows, axis=1, keepdims=True))
                M.append(Ap + V2 @ K)
                active.append(tuple(S))
        if not H:
            raise LayoutError("no region found: the sectors admit no allocation")
        return cls(layout, H, np.array(M), active)

    # ---------------------------------------------------------------- online
    def region_of(self, tau: np.ndarray) -> int:
        """Index of the region holding tau, or -1 (no region: sectors infeasible)."""
        v = self._H_all @ tau
        worst = np.maximum.reduceat(v, self._starts)
        r = int(np.argmin(worst))
        return r if worst[r] <= _FEAS_TOL * max(1.0, float(np.max(np.abs(tau)))) else -1

    def _solve(self, tau):
        r = self.region_of(tau)
        if r < 0:
            return least_violation(self.layout, tau), bool(not np.any(tau))
        return self.M[r] @ tau, True

    def allocate_floats(self, x, y, n) -> FloatAllocation:
        """The allocation of tau = (x, y, n) in plain floats (sim.dp.float_law): about
        1 us, where :meth:`allocate` spends most of its time in numpy on 3-vectors.
        Equal to :meth:`allocate` and :meth:`allocate_batch` to rounding."""
        try:
            x, y, n = float(x), float(y), float(n)
        except (TypeError, ValueError):
            raise AllocationError(f"tau must be three numbers (X, Y, N), got "
                                  f"{(x, y, n)!r}") from None
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(n)):
            raise AllocationError(f"tau must be finite, got {[x, y, n]}")
        return self._floats.allocate(x, y, n)

    def allocate_batch(self, taus) -> dict:
        t = _check_tau(np.atleast_2d(taus))
        N = t.shape[0]
        r = self.table.lookup_batch(t)
        ok = r >= 0
        rest = np.flatnonzero(~ok)                  # boundary cells, tau = 0: every row
        if rest.size:
            worst = np.maximum.reduceat(t[rest] @ self._H_all.T, self._starts, axis=1)
            r[rest] = np.argmin(worst, axis=1)
            scale = np.maximum(1.0, np.max(np.abs(t[rest]), axis=1))
            ok[rest] = worst[np.arange(rest.size), r[rest]] <= _FEAS_TOL * scale
        T = np.empty((N, self.M.shape[1]))
        order = np.argsort(r, kind="stable")      # int16: a radix sort
        bounds = np.searchsorted(r[order], np.arange(self.n_regions + 1))
        for k in range(self.n_regions):
            idx = order[bounds[k]:bounds[k + 1]]
            T[idx] = t[idx] @ self.M[k].T
        for i in np.flatnonzero(~ok):     # tau = 0 is in a region (every row gives 0)
            T[i] = least_violation(self.layout, t[i])
        thrust, angle = self._thrust_and_angle(T)
        return {"thrust": thrust, "angle_deg": angle, "T_ex": T, "feasible": ok,
                "region": r.astype(np.intp)}

    def _thrust_and_angle(self, T: np.ndarray):
        """Thrusts and force directions (deg) of T_ex rows: the local force rotated by
        each centre direction, one arctan2 (layout.thrust_and_angle to rounding)."""
        tx, ty = T[:, 0::2], T[:, 1::2]
        thrust = tx * tx
        thrust += ty * ty
        np.sqrt(thrust, out=thrust)
        cs, sn = self._rot[:, 0], self._rot[:, 1]
        ux = cs * tx
        ux -= sn * ty
        uy = sn * tx
        uy += cs * ty
        angle = np.arctan2(uy, ux, out=ux)
        angle *= 180.0 / np.pi
        idle = thrust <= 1e-12
        if idle.any():
            angle[idle] = np.broadcast_to(self._idle_deg, angle.shape)[idle]
        return thrust, angle


def _has_interior(rows: np.ndarray, linprog) -> bool:
    """Whether {tau : rows tau <= 0, |tau|_inf <= 1} has a ball of radius > 1e-7."""
    if rows.shape[0] == 0:
        return True
    norms = np.linalg.norm(rows, axis=1)
    # variables (tau, r): maximise r s.t. rows tau + r |row| <= 0, -1 <= tau <= 1, r <= 1
    A = np.hstack([rows, norms[:, None]])
    res = linprog(c=[0, 0, 0, -1], A_ub=A, b_ub=np.zeros(len(rows)),
                  bounds=[(-1, 1)] * 3 + [(0, 1)], method="highs")
    return bool(res.status == 0 and -res.fun > 1e-7)


def make_allocator(method: str, layout: ThrusterLayout):
    """An allocator by name (:data:`ALLOCATORS`); ``explicit`` builds its regions
    (shipdata.dp stores and reloads them)."""
    check_allocator(method)
    if method == "conventional":
        return ConventionalAllocator(layout)
    if method == "qp":
        return QPAllocator(layout)
    return ExplicitAllocator.build(layout)
