"""Fixed-step simulation core: ship (AII.1) + steering gear (AII.2) + output disturbance.

State and equations
-------------------
The second-order Nomoto model (AII.1) contains delta', which is discontinuous when
the gear hits its rate limit. It is integrated without differentiating delta by
the auxiliary state ``z = T1 T2 r' - K T3 delta``::

    r'     = (z + K T3 delta) / (T1 T2)
    z'     = -(T1 + T2) r' - r - alpha r^3 + K delta          (AII.1)
    delta' = clip((delta* - delta) / TE, -rate, +rate)         (AII.2)
    psi'   = r + i(t)

with delta* clipped to the rudder limit first, so |delta| never exceeds it. The
disturbance i(t) is a yaw rate added at the output (the heading is the ship's
response plus the integral of i), as in the seed's Fig. 2.7 and Fig. 4.1. Helm
command and disturbance are held constant over a step (zero-order hold) and the
step is classical fourth-order Runge-Kutta with a fixed dt. With TE = 0 the gear
is simulated as a lag of one step (TE = dt), i.e. an ideal rate-limited servo. A gear
faster than RK4 can integrate at the step (0 < TE < dt / 2.785, the method's stability
limit on the lag's real pole: the rudder oscillated and grew) is refused with a message
(ShipParamError) saying to give TE = 0 or a shorter step.

Two APIs, one set of equations:

- :class:`Simulation` - one trial, ``step(helm_command, disturbance) -> ShipState``,
  for the real-time loop: the RK4 step is written out on Python floats (no tuples,
  generators or numpy per step; faster than a textbook plain-Python RK4 loop, see
  ``python -m benchmarks core``);
- :class:`BatchSimulation` - many independent trials at once, vectorised over the
  trial axis with numpy in preallocated buffers (every operation in place), for
  headless sweeps.

Both evaluate the same IEEE operations in the same order (:func:`_derivatives` is the
reference form; the two steppers spell it out), so a batch equals the per-step API
trial by trial bit for bit, and reruns are bit-identical (``tests/test_core.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, NamedTuple, Sequence

import numpy as np

from .ship import ShipParamError, ShipParams

__all__ = ["DEFAULT_DT", "ShipState", "Simulation", "BatchSimulation", "BatchState",
           "derivatives", "batch_derivatives", "model_params", "RK4_LAG_LIMIT"]

DEFAULT_DT = 0.05
"""Default fixed time step (s)."""


def _derivatives(x, u, d, p, lo, hi):
    """Right-hand side of the state equations above.

    ``x = (psi, r, z, delta)``; ``u`` commanded rudder (already limited); ``d``
    yaw-rate disturbance; ``p = (K, T1, T2, T3, alpha, TE, rate)``. ``lo``/``hi``
    are min/max functions (builtins for floats, numpy ufuncs for arrays).
    """
    psi, r, z, delta = x
    K, T1, T2, T3, alpha, TE, rate = p
    ddelta = lo(hi((u - delta) / TE, -rate), rate)
    rdot = (z + K * T3 * delta) / (T1 * T2)
    zdot = -(T1 + T2) * rdot - r - alpha * (r * r * r) + K * delta
    return (r + d, rdot, zdot, ddelta)


RK4_LAG_LIMIT = 2.785
"""RK4 is stable on a real pole -1/TE while dt / TE is under 2.785 (its stability
region on the negative real axis ends at -2.7853)."""


def _params(ship: ShipParams, dt: float) -> tuple:
    if 0 < ship.TE_eff < dt / RK4_LAG_LIMIT:
        raise ShipParamError(
            f"ship {ship.name!r}: steering-gear TE {ship.TE_eff:g} s (with {ship.pumps} pump "
            f"unit{'s' if ship.pumps > 1 else ''}) is too fast for the time step {dt:g} s: "
            f"fourth-order Runge-Kutta on the gear's lag is unstable below TE = dt / "
            f"{RK4_LAG_LIMIT:g} = {dt / RK4_LAG_LIMIT:.3g} s. Give TE = 0 for an ideal "
            f"rate-limited servo (a lag of one step), or a TE of at least that")
    TE = ship.TE_eff if ship.TE_eff > 0 else dt
    return (ship.K, ship.T1, ship.T2, ship.T3, ship.alpha, TE, ship.rate_max_eff)


def derivatives(x, u: float, d: float, p: tuple) -> tuple:
    """The state equations of the module docstring for one trial (plain floats):
    ``x = (psi, r, z, delta)``, ``u`` commanded rudder already limited, ``d`` yaw-rate
    disturbance, ``p`` from :func:`model_params`."""
    return _derivatives(x, u, d, p, min, max)


def model_params(ship: ShipParams, dt: float = DEFAULT_DT) -> tuple:
    """``(K, T1, T2, T3, alpha, TE, rate)`` as the core integrates them (TE = 0 becomes
    dt; a TE RK4 cannot integrate at ``dt`` is refused: module docstring)."""
    return _params(ship, dt)


def batch_derivatives(x, u, d, p) -> tuple:
    """The state equations of the module docstring over arrays (numpy ufuncs): ``x``
    rows (psi, r, z, delta), ``p`` from :func:`model_params` (scalars or arrays)."""
    return _derivatives(x, u, d, p, np.minimum, np.maximum)


def _check_dt(dt: float) -> float:
    if not (isinstance(dt, (int, float)) and np.isfinite(dt) and 0 < dt <= 1.0):
        raise ValueError(f"time step dt must be in (0, 1] s, got {dt!r}")
    return float(dt)


class ShipState(NamedTuple):
    """State after a step. Angles in rad, rates in rad/s, time in s.

    ``r`` is the ship's own yaw rate; the rate a compass or rate gyro shows is
    ``r + disturbance`` (:attr:`observed_rate`). A named tuple: one is made per step.
    """

    t: float
    psi: float
    r: float
    delta: float
    delta_cmd: float
    disturbance: float
    z: float = 0.0

    @property
    def observed_rate(self) -> float:
        """Yaw rate seen on board: ship rate plus the output disturbance (rad/s)."""
        return self.r + self.disturbance


_new_state = tuple.__new__


def _step_constants(p: tuple, dt: float) -> tuple:
    """What a step multiplies by, computed once: the same products and sums
    :func:`_derivatives` forms (K T3, T1 T2, -(T1 + T2), -rate) and the RK4 weights
    (0.5 dt, dt / 6), so the bits are those of the reference form."""
    K, T1, T2, T3, alpha, TE, rate = p
    return (K, K * T3, T1 * T2, -(T1 + T2), alpha, TE, rate, -rate, 0.5 * dt, dt, dt / 6.0)


def _float_stage(r, z, e, u, d, c):
    """:func:`_derivatives` on floats at (r, z, delta), term by term with the constants
    of :func:`_step_constants` (``max``/``min`` as the comparisons they make):
    returns (psi', r', z', delta')."""
    K, KT3, T12, nT, alpha, TE, rate, nrate = c[:8]
    q = (u - e) / TE
    q = nrate if nrate > q else q                   # max(q, -rate)
    rd = (z + KT3 * e) / T12
    return (r + d, rd, nT * rd - r - alpha * (r * r * r) + K * e,
            rate if rate < q else q)                # min(., rate)


class Simulation:
    """One trial, stepped by the caller at a fixed ``dt`` (s).

    Parameters
    ----------
    ship : ShipParams
    dt : float
        Fixed time step (s); the step API refuses nothing else.
    psi0 : float
        Initial heading (rad).
    """

    def __init__(self, ship: ShipParams, dt: float = DEFAULT_DT, psi0: float = 0.0):
        self.ship = ship
        self.dt = _check_dt(dt)
        self._p = _params(ship, self.dt)
        self._c = _step_constants(self._p, self.dt)
        self._limit = ship.rudder_max
        self.reset(psi0)

    def reset(self, psi0: float = 0.0) -> ShipState:
        """Back to t = 0, at rest on heading ``psi0`` (rad), rudder amidships."""
        self._n = 0
        self._psi, self._r, self._z, self._delta = float(psi0), 0.0, 0.0, 0.0
        self.state = ShipState(0.0, float(psi0), 0.0, 0.0, 0.0, 0.0, 0.0)
        return self.state

    def step(self, helm_command: float, disturbance: float = 0.0) -> ShipState:
        """Advance one ``dt`` with commanded rudder ``helm_command`` (rad) and
        yaw-rate disturbance ``disturbance`` (rad/s), both held over the step.

        The four RK4 stages of (AII.1)-(AII.2) are :func:`_float_stage` on floats. The
        heading does not enter any derivative, so only its final sum is formed."""
        lim = self._limit
        u = float(helm_command)
        u = u if u < lim else lim                       # min(lim, u)
        u = u if u > -lim else -lim                     # max(-lim, .)
        d = float(disturbance)
        c = self._c
        h, dt, dt6 = c[8], c[9], c[10]
        r0, z0, e0 = self._r, self._z, self._delta
        p1, r1, z1, e1 = _float_stage(r0, z0, e0, u, d, c)
        p2, r2, z2, e2 = _float_stage(r0 + h * r1, z0 + h * z1, e0 + h * e1, u, d, c)
        p3, r3, z3, e3 = _float_stage(r0 + h * r2, z0 + h * z2, e0 + h * e2, u, d, c)
        p4, r4, z4, e4 = _float_stage(r0 + dt * r3, z0 + dt * z3, e0 + dt * e3, u, d, c)
        psi = self._psi + dt6 * (p1 + 2.0 * p2 + 2.0 * p3 + p4)
        r = r0 + dt6 * (r1 + 2.0 * r2 + 2.0 * r3 + r4)
        z = z0 + dt6 * (z1 + 2.0 * z2 + 2.0 * z3 + z4)
        e = e0 + dt6 * (e1 + 2.0 * e2 + 2.0 * e3 + e4)
        self._psi, self._r, self._z, self._delta = psi, r, z, e
        self._n += 1
        self.state = _new_state(ShipState, (self._n * dt, psi, r, e, u, d, z))
        return self.state


@dataclass(frozen=True)
class BatchState:
    """Arrays over trials, same fields as :class:`ShipState`."""

    t: float
    psi: np.ndarray
    r: np.ndarray
    delta: np.ndarray
    delta_cmd: np.ndarray
    disturbance: np.ndarray


def _column(values: np.ndarray):
    """A coefficient over trials: one float when every trial has the same (a scalar
    operand streams less memory; the products are the same bits), else the array."""
    first = values[0]
    if np.all(values == first) and np.all(np.signbit(values) == np.signbit(first)):
        return float(first)
    return values.copy()


class BatchSimulation:
    """Many independent trials stepped together, vectorised over trials.

    Parameters
    ----------
    ships : ShipParams or sequence of ShipParams
        One ship for all trials, or one per trial.
    n_trials : int
        Number of trials (taken from ``ships`` when a sequence is given).
    dt : float
        Fixed time step (s).

    The state and every intermediate of a step live in buffers allocated once and are
    updated in place; a step allocates only the arrays of the :class:`BatchState` it
    returns (copies, so a state stays valid after later steps).
    """

    def __init__(
        self,
        ships: ShipParams | Sequence[ShipParams],
        n_trials: int | None = None,
        dt: float = DEFAULT_DT,
        psi0=0.0,
    ):
        self.dt = _check_dt(dt)
        if isinstance(ships, ShipParams):
            if n_trials is None or n_trials < 1:
                raise ValueError(f"n_trials must be >= 1, got {n_trials!r}")
            ships = [ships] * n_trials
        ships = list(ships)
        if not ships:
            raise ValueError("BatchSimulation needs at least one ship")
        self.n_trials = n = len(ships)
        table = np.array([_step_constants(_params(s, self.dt), self.dt)[:8] for s in ships],
                         dtype=float)
        self._c = tuple(_column(table[:, j]) for j in range(table.shape[1]))
        self._limit = _column(np.array([s.rudder_max for s in ships], dtype=float))
        self._neg_limit = -self._limit
        self._k = np.empty((4, 4, n))       # k1..k4, rows (psi, r, z, delta)
        self._xs = np.empty((3, n))           # a stage's (r, z, delta)
        self._tmp = np.empty((3, n))
        self.reset(psi0)

    def reset(self, psi0=0.0) -> BatchState:
        """All trials back to t = 0 at rest on heading ``psi0`` (rad, scalar or array)."""
        n = self.n_trials
        self._n = 0
        self._x = np.zeros((4, n))
        self._x[0] = np.broadcast_to(np.asarray(psi0, dtype=float), (n,))
        zero = np.zeros(n)
        self.state = BatchState(0.0, self._x[0].copy(), zero, zero, zero, zero)
        return self.state

    def _stage(self, x, u, d, k) -> None:
        """One evaluation of :func:`_derivatives` at ``x = (r, z, delta)`` into
        ``k = (psi', r', z', delta')``, in place, the same operations in the same order."""
        K, KT3, T12, nT, alpha, TE, rate, nrate = self._c
        r, z, e = x
        kp, kr, kz, ke = k
        tmp = self._tmp[0]
        np.subtract(u, e, out=ke)
        np.divide(ke, TE, out=ke)
        np.maximum(ke, nrate, out=ke)
        np.minimum(ke, rate, out=ke)
        np.multiply(KT3, e, out=kr)
        np.add(z, kr, out=kr)
        np.divide(kr, T12, out=kr)
        np.multiply(nT, kr, out=kz)
        np.subtract(kz, r, out=kz)
        np.multiply(r, r, out=tmp)
        np.multiply(tmp, r, out=tmp)
        np.multiply(alpha, tmp, out=tmp)
        np.subtract(kz, tmp, out=kz)
        np.multiply(K, e, out=tmp)
        np.add(kz, tmp, out=kz)
        np.add(r, d, out=kp)

    def state_rows(self) -> np.ndarray:
        """A copy of the state, rows (psi, r, z, delta) over trials."""
        return self._x.copy()

    def set_trials(self, index, rows: np.ndarray) -> None:
        """Overwrite the state of trials ``index`` with ``rows`` (psi, r, z, delta):
        for a maneuver that re-integrates a step it splits (sim.maneuvers)."""
        self._x[:, index] = rows

    def step(self, helm_command, disturbance=0.0) -> BatchState:
        """Advance every trial one ``dt``; inputs broadcast to (n_trials,)."""
        n = self.n_trials
        u = np.maximum(np.broadcast_to(np.asarray(helm_command, dtype=float), (n,)),
                       self._neg_limit)
        np.minimum(u, self._limit, out=u)
        d = np.broadcast_to(np.asarray(disturbance, dtype=float), (n,))
        x0, k, xs, tmp = self._x, self._k, self._xs, self._tmp
        h, dt = 0.5 * self.dt, self.dt
        self._stage(x0[1:], u, d, k[0])
        for j, w in ((1, h), (2, h), (3, dt)):      # stages 2-4 at x + w k_(j-1)
            np.multiply(w, k[j - 1, 1:], out=tmp)
            np.add(x0[1:], tmp, out=xs)
            self._stage(xs, u, d, k[j])
        # x + dt/6 (k1 + 2 k2 + 2 k3 + k4), in place (k2, k3 scaled where they are)
        k1, k2, k3, k4 = k
        k2 *= 2.0
        np.add(k1, k2, out=k2)
        k3 *= 2.0
        np.add(k2, k3, out=k2)
        np.add(k2, k4, out=k2)
        k2 *= self.dt / 6.0
        x0 += k2
        self._n += 1
        # the returned state owns its arrays (valid after later steps)
        self.state = BatchState(self._n * self.dt, x0[0].copy(), x0[1].copy(), x0[3].copy(),
                                u, d)
        return self.state

    def run(
        self,
        n_steps: int,
        controller: Callable[[BatchState], np.ndarray] | None = None,
        disturbance: np.ndarray | None = None,
        helm: np.ndarray | None = None,
    ) -> dict[str, np.ndarray]:
        """Run ``n_steps`` and return histories of shape (n_trials, n_steps + 1).

        The rudder command at each step is ``controller(state)`` (closed loop) or
        ``helm[:, k]`` (open loop); ``disturbance[:, k]`` is the yaw-rate input of
        step k (rad/s). Inputs are read and histories written as contiguous rows
        (one per step), transposed once at the end.
        """
        n = self.n_trials
        if (controller is None) == (helm is None):
            raise ValueError("give exactly one of controller or helm")
        dist = np.zeros((n, n_steps)) if disturbance is None else np.asarray(disturbance, float)
        if dist.shape != (n, n_steps):
            raise ValueError(f"disturbance must have shape {(n, n_steps)}, got {dist.shape}")
        rows = np.ascontiguousarray(dist.T)
        helm_rows = None if helm is None else np.ascontiguousarray(np.asarray(helm, float).T)
        names = ("psi", "r", "delta", "delta_cmd", "disturbance")
        hist = {k: np.empty((n_steps + 1, n)) for k in names}
        state = self.state
        for name in names:
            hist[name][0] = getattr(state, name)
        for k in range(n_steps):
            cmd = controller(state) if controller is not None else helm_rows[k]
            state = self.step(cmd, rows[k])
            for name in names:
                hist[name][k + 1] = getattr(state, name)
        out = {k: np.ascontiguousarray(v.T) for k, v in hist.items()}
        out["t"] = np.arange(n_steps + 1) * self.dt
        return out
