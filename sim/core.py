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
is simulated as a lag of one step (TE = dt), i.e. an ideal rate-limited servo.

Two APIs share one kernel:

- :class:`Simulation` - one trial, ``step(helm_command, disturbance) -> ShipState``,
  for the real-time loop (Python floats, no numpy overhead per step);
- :class:`BatchSimulation` - many independent trials at once, vectorised over the
  trial axis with numpy, for headless sweeps.

The arithmetic is the same IEEE operations in the same order, so a batch equals
the per-step API trial by trial bit for bit, and reruns are bit-identical.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from .ship import ShipParams

__all__ = ["DEFAULT_DT", "ShipState", "Simulation", "BatchSimulation", "BatchState",
           "derivatives", "model_params"]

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


def _rk4(x, u, d, p, dt, lo, hi):
    """One classical Runge-Kutta step of :func:`_derivatives` with u, d held."""
    k1 = _derivatives(x, u, d, p, lo, hi)
    x2 = tuple(xi + 0.5 * dt * ki for xi, ki in zip(x, k1))
    k2 = _derivatives(x2, u, d, p, lo, hi)
    x3 = tuple(xi + 0.5 * dt * ki for xi, ki in zip(x, k2))
    k3 = _derivatives(x3, u, d, p, lo, hi)
    x4 = tuple(xi + dt * ki for xi, ki in zip(x, k3))
    k4 = _derivatives(x4, u, d, p, lo, hi)
    return tuple(
        xi + dt / 6.0 * (a + 2.0 * b + 2.0 * c + e)
        for xi, a, b, c, e in zip(x, k1, k2, k3, k4)
    )


def _params(ship: ShipParams, dt: float) -> tuple:
    TE = ship.TE_eff if ship.TE_eff > 0 else dt
    return (ship.K, ship.T1, ship.T2, ship.T3, ship.alpha, TE, ship.rate_max_eff)


def derivatives(x, u: float, d: float, p: tuple) -> tuple:
    """The state equations of the module docstring for one trial (plain floats):
    ``x = (psi, r, z, delta)``, ``u`` commanded rudder already limited, ``d`` yaw-rate
    disturbance, ``p`` from :func:`model_params`."""
    return _derivatives(x, u, d, p, min, max)


def model_params(ship: ShipParams, dt: float = DEFAULT_DT) -> tuple:
    """``(K, T1, T2, T3, alpha, TE, rate)`` as the core integrates them (TE = 0 becomes dt)."""
    return _params(ship, dt)


def _check_dt(dt: float) -> float:
    if not (isinstance(dt, (int, float)) and np.isfinite(dt) and 0 < dt <= 1.0):
        raise ValueError(f"time step dt must be in (0, 1] s, got {dt!r}")
    return float(dt)


@dataclass(frozen=True)
class ShipState:
    """State after a step. Angles in rad, rates in rad/s, time in s.

    ``r`` is the ship's own yaw rate; the rate a compass or rate gyro shows is
    ``r + disturbance`` (:attr:`observed_rate`).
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
        self._limit = ship.rudder_max
        self.reset(psi0)

    def reset(self, psi0: float = 0.0) -> ShipState:
        """Back to t = 0, at rest on heading ``psi0`` (rad), rudder amidships."""
        self._n = 0
        self._x = (float(psi0), 0.0, 0.0, 0.0)
        self.state = ShipState(0.0, float(psi0), 0.0, 0.0, 0.0, 0.0, 0.0)
        return self.state

    def step(self, helm_command: float, disturbance: float = 0.0) -> ShipState:
        """Advance one ``dt`` with commanded rudder ``helm_command`` (rad) and
        yaw-rate disturbance ``disturbance`` (rad/s), both held over the step."""
        u = max(-self._limit, min(self._limit, float(helm_command)))
        d = float(disturbance)
        self._x = _rk4(self._x, u, d, self._p, self.dt, min, max)
        self._n += 1
        psi, r, z, delta = self._x
        self.state = ShipState(self._n * self.dt, psi, r, delta, u, d, z)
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
        self.n_trials = len(ships)
        table = np.array([_params(s, self.dt) for s in ships], dtype=float)
        self._p = tuple(table[:, j].copy() for j in range(table.shape[1]))
        self._limit = np.array([s.rudder_max for s in ships], dtype=float)
        self.reset(psi0)

    def reset(self, psi0=0.0) -> BatchState:
        """All trials back to t = 0 at rest on heading ``psi0`` (rad, scalar or array)."""
        n = self.n_trials
        psi = np.broadcast_to(np.asarray(psi0, dtype=float), (n,)).copy()
        self._n = 0
        self._x = (psi, np.zeros(n), np.zeros(n), np.zeros(n))
        zero = np.zeros(n)
        self.state = BatchState(0.0, psi.copy(), zero, zero, zero, zero)
        return self.state

    def step(self, helm_command, disturbance=0.0) -> BatchState:
        """Advance every trial one ``dt``; inputs broadcast to (n_trials,)."""
        n = self.n_trials
        u = np.broadcast_to(np.asarray(helm_command, dtype=float), (n,))
        u = np.minimum(np.maximum(u, -self._limit), self._limit)
        d = np.broadcast_to(np.asarray(disturbance, dtype=float), (n,))
        self._x = _rk4(self._x, u, d, self._p, self.dt, np.minimum, np.maximum)
        self._n += 1
        psi, r, _z, delta = self._x
        self.state = BatchState(self._n * self.dt, psi, r, delta, u, d)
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
        step k (rad/s). Preallocated arrays; no growth per step.
        """
        n = self.n_trials
        if (controller is None) == (helm is None):
            raise ValueError("give exactly one of controller or helm")
        dist = np.zeros((n, n_steps)) if disturbance is None else np.asarray(disturbance, float)
        if dist.shape != (n, n_steps):
            raise ValueError(f"disturbance must have shape {(n, n_steps)}, got {dist.shape}")
        out = {k: np.empty((n, n_steps + 1)) for k in ("psi", "r", "delta", "delta_cmd", "disturbance")}
        state = self.state
        for name in out:
            out[name][:, 0] = getattr(state, name)
        for k in range(n_steps):
            cmd = controller(state) if controller is not None else helm[:, k]
            state = self.step(cmd, dist[:, k])
            for name in out:
                out[name][:, k + 1] = getattr(state, name)
        out["t"] = np.arange(n_steps + 1) * self.dt
        return out
