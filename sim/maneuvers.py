"""Standard full-scale maneuvers on the trial core: ship (AII.1) and steering gear (AII.2),
rate limit and pump units included, calm water, vectorised over ships
(sim.core.BatchSimulation).

- zig-zag (Kempf): rudder to +delta; at heading +psi_e to -delta; at -psi_e to +delta;
  overshoots are how far the heading swings past each execute heading;
- turning circle: rudder to delta and held; the track is integrated from the heading at
  the ship's constant speed V;
- direct (Dieudonne) spiral: steady yaw rate at each rudder angle, stepping down from
  starboard to port and back, so a course-unstable ship shows its hysteresis loop;
- reverse (Bech) spiral: a rate controller holds each yaw rate and the steady rudder is
  read, so the whole S-curve of K delta = r + alpha r^3, its unstable branch included,
  is traced;
- pull-out: from a steady turn the rudder is returned to midships; the residual yaw rate
  is 0 for a course-stable ship and r = +-(-1/alpha)^(1/2) for an unstable one.

A Nomoto model has no sway or surge: it gives no drift angle, no speed loss in the
turn and no heel, so the track is that of a ship turning at its approach speed with
its heading along its path; advance, transfer and tactical diameter are those of that
idealisation (and of the pivot point, not of the centre of gravity). Everything is in
SI (rad, rad/s, s, m) unless a name says deg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .core import DEFAULT_DT, BatchSimulation, Simulation, batch_derivatives, model_params
from .ship import ShipParams

__all__ = ["ManeuverError", "ZigZag", "zigzag", "TurningCircle", "turning_circle",
           "Spiral", "direct_spiral", "reverse_spiral", "PullOut", "pull_out",
           "spiral_loop_width"]

DT = DEFAULT_DT

SPIRAL_DT = 2 * DEFAULT_DT
"""The direct spiral's step (s): its 41 holds of at least 120 s take half the time at
twice the core's dt, and the steady yaw rates agree with those at DT within 7e-6 deg/s
(measured on A10-10 and S10-0)."""


class ManeuverError(ValueError):
    """A maneuver cannot be run as asked."""


def _angle(name: str, deg: float, lo: float, hi: float) -> float:
    if isinstance(deg, bool) or not isinstance(deg, (int, float)) or not math.isfinite(deg):
        raise ManeuverError(f"{name} must be a finite number of degrees, got {deg!r}")
    if not lo < deg <= hi:
        raise ManeuverError(f"{name} must be in ({lo:g}, {hi:g}] deg, got {deg:g}")
    return math.radians(deg)


def _rudder(ships, deg: float, name: str = "rudder angle") -> float:
    top = min(s.rudder_max for s in ships)
    return _angle(name, deg, 0.0, math.degrees(top) + 1e-9)


@dataclass(frozen=True)
class ZigZag:
    """A zig-zag delta/psi_e: overshoots (deg), times (s) from the first rudder order,
    and the histories (t s, psi rad, delta rad, r rad/s). ``checked`` is False when the reversed
    rudder never checked the swing (the heading ran a full turn past an execute: a
    course-unstable ship whose loop 2 delta_c is wider than 2 delta); the overshoots
    not reached are then nan."""

    ship: str
    rudder_deg: float
    execute_deg: float
    first_overshoot_deg: float
    second_overshoot_deg: float
    initial_turning_time_s: float
    time_to_second_execute_s: float
    checked: bool
    t: np.ndarray
    psi: np.ndarray
    delta: np.ndarray
    r: np.ndarray

    def summary(self) -> dict:
        """The figures; an overshoot the rudder never checked is None, and ``unchecked``
        names it."""
        d = {k: getattr(self, k) for k in ("ship", "rudder_deg", "execute_deg",
                                           "first_overshoot_deg", "second_overshoot_deg",
                                           "initial_turning_time_s",
                                           "time_to_second_execute_s", "checked")}
        missing = [k for k in ("first_overshoot_deg", "second_overshoot_deg") if d[k] != d[k]]
        for k in ("first_overshoot_deg", "second_overshoot_deg", "initial_turning_time_s",
                  "time_to_second_execute_s"):
            d[k] = None if d[k] != d[k] else d[k]
        if missing:
            d["unchecked"] = (f"{' and '.join(k.split('_')[0] for k in missing)} "
                              f"overshoot{'s' if len(missing) > 1 else ''} not reached: the "
                              f"reversed rudder never checked the swing (a loop wider than "
                              f"2 x {self.rudder_deg:g} deg)")
        return d

    def histories(self) -> dict:
        """Time histories: t (s), heading and rudder (deg), yaw rate (deg/s)."""
        return {"t_s": self.t, "heading_deg": np.degrees(self.psi),
                "rudder_deg": np.degrees(self.delta), "yaw_rate_degps": np.degrees(self.r)}


def zigzag(ships: list[ShipParams], rudder_deg: float = 10.0, execute_deg: float | None = None,
           dt: float = DT) -> list[ZigZag]:
    """Zig-zag rudder_deg/execute_deg on each ship (calm water, from a straight course)."""
    ships = list(ships)
    d = _rudder(ships, rudder_deg)
    e = _angle("execute heading", rudder_deg if execute_deg is None else execute_deg, 0.0, 90.0)
    n = len(ships)
    sim = BatchSimulation(ships, dt=dt)
    limit_s = max(600.0, 60 * max(s.L_over_V for s in ships))
    steps = int(limit_s / dt)
    sign = np.ones(n)                      # rudder side: +1 starboard, -1 port
    stage = np.zeros(n, int)               # executes done (0..3)
    t_exec = np.full((n, 3), np.nan)
    peak = np.zeros((n, 2))
    lost = np.zeros(n, bool)
    psi_h, delta_h, r_h = (np.empty((n, steps + 1)) for _ in range(3))
    psi_h[:, 0] = delta_h[:, 0] = r_h[:, 0] = 0.0
    params = _param_columns(ships, dt)
    for k in range(steps):
        before = sim.state_rows()
        command = sign * d
        state = sim.step(command)
        psi, r, delta = state.psi, state.r, state.delta
        hit = np.where(sign > 0, psi >= e, psi <= -e) & (stage < 3) & ~lost
        if hit.any():          # the rudder reverses where the heading crossed the execute
            at = _execute_within_step(sim, before, psi, command, np.where(sign > 0, e, -e),
                                      hit, params, dt)
            t_exec[hit, np.minimum(stage[hit], 2)] = (k + at) * dt
            psi, r, _, delta = sim.state_rows()
        psi_h[:, k + 1], delta_h[:, k + 1], r_h[:, k + 1] = psi, delta, r
        for j in (0, 1):                    # overshoot after execute j + 1
            on = stage == j + 1
            peak[on, j] = np.maximum(peak[on, j], (psi[on] * (1 if j == 0 else -1)) - e)
        stage = stage + hit
        sign = np.where(hit, -sign, sign)
        lost |= np.abs(psi) > e + 2 * math.pi
        if np.all((stage >= 3) | lost):
            psi_h, delta_h, r_h = psi_h[:, :k + 2], delta_h[:, :k + 2], r_h[:, :k + 2]
            break
    t = np.arange(psi_h.shape[1]) * dt
    out = []
    for i, s in enumerate(ships):
        done = stage[i]
        out.append(ZigZag(s.name, rudder_deg, math.degrees(e),
                          math.degrees(peak[i, 0]) if done >= 2 else float("nan"),
                          math.degrees(peak[i, 1]) if done >= 3 else float("nan"),
                          float(t_exec[i, 0]), float(t_exec[i, 1]), bool(done >= 3),
                          t, psi_h[i], delta_h[i], r_h[i]))
    return out


def _param_columns(ships: list[ShipParams], dt: float) -> tuple:
    """The core's parameters (sim.core.model_params) as arrays over ships."""
    return tuple(np.array(c, dtype=float) for c in zip(*(model_params(s, dt) for s in ships)))


def _rk4(x, u, p, h):
    """One classical RK4 step of length ``h`` (array over trials) of the core's equations
    (sim.core.batch_derivatives) from rows ``x`` with rudder command ``u`` held."""
    def f(y):
        return np.array(batch_derivatives(y, u, 0.0, p))
    k1 = f(x)
    k2 = f(x + 0.5 * h * k1)
    k3 = f(x + 0.5 * h * k2)
    k4 = f(x + h * k3)
    return x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _execute_within_step(sim, before, psi, command, target, hit, params, dt) -> np.ndarray:
    """Re-integrate the step in which trials ``hit`` crossed their execute heading
    ``target``: the old rudder order up to the crossing (linear in the heading, a
    fraction ``at`` of the step), the reversed order after it, so the execute is not
    late by up to a step (which biased overshoots up on fast ships). Returns ``at``."""
    idx = np.flatnonzero(hit)
    p0, p1 = before[0, idx], psi[idx]
    at = np.clip((target[idx] - p0) / np.where(p1 != p0, p1 - p0, 1.0), 0.0, 1.0)
    p = tuple(c[idx] for c in params)
    x = _rk4(before[:, idx], command[idx], p, at * dt)
    sim.set_trials(idx, _rk4(x, -command[idx], p, (1.0 - at) * dt))
    return at


@dataclass(frozen=True)
class TurningCircle:
    """Advance, transfer, tactical diameter (m; at 90 and 180 deg of heading change), the
    steady turning rate (deg/s) and diameter (m), and the track (x ahead, y to starboard),
    heading (rad) and yaw rate (rad/s) over time."""

    ship: str
    rudder_deg: float
    advance_m: float
    transfer_m: float
    tactical_diameter_m: float
    steady_rate_degps: float
    steady_diameter_m: float
    L: float
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    psi: np.ndarray
    r: np.ndarray

    def summary(self) -> dict:
        d = {k: getattr(self, k) for k in ("ship", "rudder_deg", "advance_m", "transfer_m",
                                           "tactical_diameter_m", "steady_rate_degps",
                                           "steady_diameter_m")}
        d.update(advance_L=self.advance_m / self.L,
                 transfer_L=self.transfer_m / self.L,
                 tactical_diameter_L=self.tactical_diameter_m / self.L)
        return d

    def histories(self) -> dict:
        """Time histories: t (s), heading (deg), track x ahead and y to starboard (m)."""
        return {"t_s": self.t, "heading_deg": np.degrees(self.psi),
                "yaw_rate_degps": np.degrees(self.r), "x_m": self.x, "y_m": self.y}


def _at_heading(psi, values, target):
    """``values`` where the (increasing) heading first reaches ``target`` (interpolated)."""
    k = int(np.argmax(psi >= target))
    if psi[k] < target:
        return float("nan")
    if k == 0:
        return float(values[0])
    f = (target - psi[k - 1]) / (psi[k] - psi[k - 1])
    return float(values[k - 1] + f * (values[k] - values[k - 1]))


def turning_circle(ships: list[ShipParams], rudder_deg: float = 35.0, dt: float = DT,
                   turn_deg: float = 540.0) -> list[TurningCircle]:
    """Rudder to ``rudder_deg`` (starboard) from a straight course until the heading has
    changed ``turn_deg``."""
    ships = list(ships)
    d = _rudder(ships, rudder_deg)
    sim = BatchSimulation(ships, dt=dt)
    V = np.array([s.V for s in ships])
    limit = max(1200.0, 200 * max(s.L_over_V for s in ships))
    psi_h, r_h = [np.zeros(len(ships))], [np.zeros(len(ships))]
    for _ in range(int(limit / dt)):
        st = sim.step(d)
        psi_h.append(st.psi.copy())
        r_h.append(st.r.copy())
        if np.all(st.psi >= math.radians(turn_deg)):
            break
    psi, r = np.array(psi_h).T, np.array(r_h).T
    t = np.arange(psi.shape[1]) * dt
    # track by the trapezoidal rule on the heading (no drift angle in a Nomoto model)
    vx, vy = V[:, None] * np.cos(psi), V[:, None] * np.sin(psi)
    x = np.concatenate([np.zeros((len(ships), 1)),
                        np.cumsum(0.5 * dt * (vx[:, 1:] + vx[:, :-1]), axis=1)], axis=1)
    y = np.concatenate([np.zeros((len(ships), 1)),
                        np.cumsum(0.5 * dt * (vy[:, 1:] + vy[:, :-1]), axis=1)], axis=1)
    out = []
    for i, s in enumerate(ships):
        r_ss = float(r[i, -1]) if psi[i, -1] >= math.radians(turn_deg) else float("nan")
        out.append(TurningCircle(
            s.name, rudder_deg, _at_heading(psi[i], x[i], math.pi / 2),
            _at_heading(psi[i], y[i], math.pi / 2), _at_heading(psi[i], y[i], math.pi),
            math.degrees(r_ss), 2 * s.V / r_ss if r_ss > 0 else float("nan"), s.L,
            t, x[i], y[i], psi[i], r[i]))
    return out


@dataclass(frozen=True)
class Spiral:
    """Steady yaw rate (deg/s) against rudder angle (deg), in the order the points were
    taken, and the loop width 2 delta_c (deg) read from them."""

    ship: str
    kind: str
    rudder_deg: np.ndarray
    rate_degps: np.ndarray
    loop_width_deg: float
    note: str = ""
    """Why no loop width was read (a direct sweep that stayed inside the loop)."""

    def summary(self) -> dict:
        d = {"ship": self.ship, "kind": self.kind,
             "loop_width_deg": None if self.loop_width_deg != self.loop_width_deg
             else self.loop_width_deg, "points": len(self.rudder_deg)}
        if self.note:
            d["note"] = self.note
        return d

    def histories(self) -> dict:
        """The points, in the order taken: rudder (deg), steady yaw rate (deg/s)."""
        return {"rudder_deg": self.rudder_deg, "rate_degps": self.rate_degps}


def spiral_loop_width(rudder_deg: np.ndarray, rate_degps: np.ndarray, kind: str) -> float:
    """2 delta_c (deg) from spiral points. Direct: the spread of rudder angles at which
    the steady rate jumps sign between consecutive points (down sweep, up sweep: the
    points on either side of each jump, averaged). Reverse: the S-curve's rudder
    extremes, each refined by a parabola through the extreme point and its
    neighbours. 0 when there is no loop; nan for a direct sweep whose rate never
    changed sign on one of its legs (it stayed inside the loop, whose width it cannot
    tell)."""
    d, r = np.asarray(rudder_deg, float), np.asarray(rate_degps, float)
    if kind == "direct":
        keep = np.abs(r) > 1e-3 * np.max(np.abs(r))       # a point on r = 0 has no side
        d, r = d[keep], r[keep]
        jumps = [0.5 * (d[k] + d[k + 1]) for k in range(len(d) - 1)
                 if np.sign(r[k]) != np.sign(r[k + 1])]
        return float(max(jumps) - min(jumps)) if len(jumps) >= 2 else float("nan")
    order = np.argsort(r)
    d, r = d[order], r[order]
    inner = np.flatnonzero((np.diff(np.sign(np.diff(d))) != 0)) + 1
    if inner.size < 2:
        return 0.0

    def vertex(k):             # the parabola through points k-1, k, k+1
        x, y = r[k - 1:k + 2], d[k - 1:k + 2]
        try:
            a, b, c = np.linalg.solve(np.vander(x, 3), y)
        except np.linalg.LinAlgError:
            return float(d[k])
        return float(c - b * b / (4 * a)) if a != 0 else float(d[k])
    ext = [vertex(k) for k in inner]
    return float(max(ext) - min(ext))


def direct_spiral(ships: list[ShipParams], max_deg: float = 20.0, step_deg: float = 1.0,
                  hold_s: float | None = None, dt: float = SPIRAL_DT) -> list[Spiral]:
    """Dieudonne's spiral: rudder from +max_deg down to -max_deg and back up in steps of
    ``step_deg``, each held ``hold_s`` (default 8 x the slowest time constant, at least
    120 s) and the yaw rate averaged over its last quarter."""
    ships = list(ships)
    top = _rudder(ships, max_deg, "spiral range")
    step = _angle("rudder step", step_deg, 0.0, math.degrees(top))
    hold = hold_s or max(120.0, 8 * max(max(abs(s.T1), s.T2, s.T3) for s in ships))
    down = np.arange(top, -top - 1e-12, -step)
    angles = np.concatenate([down, down[::-1][1:]])
    n_hold = int(hold / dt)
    tail = max(1, n_hold // 4)
    rates = np.empty((len(ships), angles.size))
    for i, ship in enumerate(ships):           # the scalar core: fastest for one ship
        sim = Simulation(ship, dt=dt)
        for j, a in enumerate(float(v) for v in angles):
            acc = 0.0
            for k in range(n_hold):
                st = sim.step(a)
                if k >= n_hold - tail:
                    acc += st.r
            rates[i, j] = acc / tail
    out = []
    for i, s in enumerate(ships):
        width = spiral_loop_width(np.degrees(angles), np.degrees(rates[i]), "direct")
        note = "" if width == width else (
            f"the sweep +-{max_deg:g} deg stayed inside the loop (the steady turn never "
            f"changed side): no loop width; sweep wider than half the loop")
        out.append(Spiral(s.name, "direct", np.degrees(angles), np.degrees(rates[i]), width,
                          note))
    return out


def reverse_spiral(ship: ShipParams, rate_max_degps: float | None = None, points: int = 81,
                   hold_s: float | None = None, dt: float = DT) -> Spiral:
    """Bech's spiral: a PI rate controller holds each of ``points`` yaw rates over
    +-``rate_max_degps`` (default: the steady rate at 3/4 of the rudder limit), and
    the rudder is averaged over the last quarter of ``hold_s`` (default 8 x the
    slowest time constant, at least 240 s)."""
    hold_s = hold_s or max(240.0, 8 * max(abs(ship.T1), ship.T2, ship.T3))
    if rate_max_degps is None:
        d = 0.75 * ship.rudder_max
        rate = _steady_rate(ship, d)
    else:
        rate = math.radians(float(rate_max_degps))
        if not (math.isfinite(rate) and rate > 0):
            raise ManeuverError(f"rate range must be > 0 deg/s, got {rate_max_degps!r}")
    if isinstance(points, bool) or not isinstance(points, int) or not 5 <= points <= 2001:
        raise ManeuverError(f"points must be a whole number from 5 to 2001, got {points!r}")
    targets = np.linspace(-rate, rate, points)
    sim = BatchSimulation(ship, n_trials=points, dt=dt)
    # Above 1/T2 the yaw rate integrates the rudder, r ~ b/s delta with
    # b = K T3 / (T1 T2); behind the gear lag TE a proportional gain crossing over at
    # 1/(2 TE) is well damped, and the integral action sits five times lower.
    b = abs(ship.K * ship.T3 / (ship.T1 * ship.T2)) or abs(ship.K / ship.T1)
    w = 1.0 / (2.0 * max(ship.TE_eff, dt))
    kp = w / b
    ki = kp * w / 5.0
    integral = np.zeros(points)
    n = int(hold_s / dt)
    tail = n // 4
    acc_d, acc_r = np.zeros(points), np.zeros(points)
    st = sim.state
    for k in range(n):
        err = targets - st.r
        integral += err * dt
        st = sim.step(kp * err + ki * integral)
        if k >= n - tail:
            acc_d += st.delta
            acc_r += st.r
    d_deg, r_deg = np.degrees(acc_d / tail), np.degrees(acc_r / tail)
    return Spiral(ship.name, "reverse", d_deg, r_deg, spiral_loop_width(d_deg, r_deg, "reverse"))


def _steady_rate(ship: ShipParams, delta: float) -> float:
    """The largest real root r of r + alpha r^3 = K delta (the outer branch)."""
    roots = np.roots([ship.alpha, 0.0, 1.0, -ship.K * delta]) if ship.alpha else \
        np.array([ship.K * delta])
    real = roots[np.abs(roots.imag) < 1e-9].real
    return float(np.max(np.abs(real)))


@dataclass(frozen=True)
class PullOut:
    """Yaw rate (deg/s) at the rudder's return to midships and its residual after
    ``settle_s``; ``settles``: the residual is under 1 % of the initial rate."""

    ship: str
    rudder_deg: float
    initial_rate_degps: float
    residual_rate_degps: float
    settles: bool
    t: np.ndarray
    r: np.ndarray

    def summary(self) -> dict:
        return {k: getattr(self, k) for k in ("ship", "rudder_deg", "initial_rate_degps",
                                              "residual_rate_degps", "settles")}

    def histories(self) -> dict:
        """Time after the rudder's return (s) and yaw rate (deg/s)."""
        return {"t_s": self.t, "rate_degps": self.r}


def pull_out(ships: list[ShipParams], rudder_deg: float = 20.0, turn_s: float | None = None,
             settle_s: float | None = None, dt: float = DT) -> list[PullOut]:
    """A steady turn at ``rudder_deg`` for ``turn_s``, then the rudder to midships for
    ``settle_s`` (defaults: 10 x the slowest time constant, at least 300 s, each)."""
    ships = list(ships)
    d = _rudder(ships, rudder_deg)
    slow = max(max(abs(s.T1), s.T2, s.T3) for s in ships)
    turn, settle = turn_s or max(300.0, 10 * slow), settle_s or max(300.0, 10 * slow)
    sim = BatchSimulation(ships, dt=dt)
    for _ in range(int(turn / dt)):
        st = sim.step(d)
    r0 = st.r.copy()
    hist = [r0]
    for _ in range(int(settle / dt)):
        hist.append(sim.step(0.0).r.copy())
    r = np.array(hist).T
    t = np.arange(r.shape[1]) * dt
    return [PullOut(s.name, rudder_deg, math.degrees(r0[i]), math.degrees(r[i, -1]),
                    bool(abs(r[i, -1]) < 0.01 * abs(r0[i])), t, np.degrees(r[i]))
            for i, s in enumerate(ships)]
