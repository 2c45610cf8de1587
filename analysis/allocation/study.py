"""The allocation paper's comparison (its Figs. 5-21, Table 2) and region counting.

Command series (the paper's Fig. 7 gives no numbers; this one is designed to match its
description): over 300 s at 10 Hz, X(t) = 0.6 sin(2 pi t / 60) and N(t) = -0.5 sin(2 pi t / 60)
in antiphase, Y(t) = 0.4 sin(2 pi t / 45 + 0.7) + 0.2 sin(2 pi t / 17): a slowly varying
station-keeping demand that passes through zero often (where unconstrained azimuths
flip), in the units of the layout.

The cost J = integral of ||T_ex|| dt (25) (the paper's "energy"; allocator units x s); the azimuth slew rate each method demands is
the largest |d delta_i / dt| of its angle commands (unwrapped), counting only samples
where the thruster delivers thrust (above 1% of its maximum in the run).

Rate-limited follower (documented way for a real thruster to follow the commands):
each azimuth turns towards its command at most ``slew_rate`` (deg/s), the shorter
way round; while the commanded thrust is below ``hold_fraction`` of the run's peak the
azimuth holds its angle (a thruster near zero thrust needs no particular direction).
The delivered force is sum_i T_i (cos, sin) at the actual angles; its error against
tau measures what following costs.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from shiphandling.sim.dp.allocation import ConventionalAllocator, ExplicitAllocator, QPAllocator
from shiphandling.sim.dp.thrusters import ThrusterLayout
from shiphandling.sim.dp.vessel import ThrusterBank
from shiphandling.sim.units import wrap_deg

__all__ = ["command_series", "MethodRun", "run_method", "follow_rate_limited",
           "count_regions_by_sampling", "face_samples", "compare_allocators", "COMPARED_SECTORS"]

COMPARED_SECTORS = (90.0, 60.0)
"""Sector half-widths (deg) of the explicit allocator in the paper's comparison."""


COMMAND_DT = 0.1
"""Sample time (s) of the allocation comparison's commanded force series."""


def command_series(duration_s: float = 300.0, dt: float = COMMAND_DT) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(0.0, duration_s + 1e-9, dt)
    X = 0.6 * np.sin(2 * np.pi * t / 60)
    N = -0.5 * np.sin(2 * np.pi * t / 60)
    Y = 0.4 * np.sin(2 * np.pi * t / 45 + 0.7) + 0.2 * np.sin(2 * np.pi * t / 17)
    return t, np.column_stack([X, Y, N])


@dataclass(frozen=True)
class MethodRun:
    name: str
    t: np.ndarray
    thrust: np.ndarray
    angle_deg: np.ndarray
    T_ex: np.ndarray
    feasible: np.ndarray

    @property
    def thrust_cost(self) -> float:
        """The cost J = integral ||T_ex|| dt (25), trapezoidal (allocator units x s)."""
        return float(np.trapezoid(np.linalg.norm(self.T_ex, axis=1), self.t))

    def max_slew_degps(self) -> float:
        dt = np.diff(self.t)[:, None]
        unwrapped = np.degrees(np.unwrap(np.radians(self.angle_deg), axis=0))
        rate = np.abs(np.diff(unwrapped, axis=0)) / dt
        on = (self.thrust[1:] > 0.01 * self.thrust.max()) & (self.thrust[:-1] > 0.01 * self.thrust.max())
        return float(np.max(np.where(on, rate, 0.0)))

    def max_abs_theta_deg(self, layout: ThrusterLayout) -> np.ndarray:
        """Per thruster: the largest |delta_i - delta_i0| commanded while it thrusts (deg);
        at most theta_max for a constrained method, up to 180 for the conventional one."""
        centers = np.degrees([t.center for t in layout.thrusters])
        rel = wrap_deg(self.angle_deg - centers)
        on = self.thrust > 1e-9
        return np.max(np.where(on, np.abs(rel), 0.0), axis=0)

    def angle_travel_deg(self) -> np.ndarray:
        """Per thruster: total azimuth travel commanded (sum of |wrapped steps|, deg)."""
        step = wrap_deg(np.diff(self.angle_deg, axis=0))
        return np.sum(np.abs(step), axis=0)


def run_method(name: str, allocator, t: np.ndarray, taus: np.ndarray) -> MethodRun:
    b = allocator.allocate_batch(taus)
    return MethodRun(name, t, b["thrust"], b["angle_deg"], b["T_ex"], b["feasible"])


def follow_rate_limited(layout: ThrusterLayout, run: MethodRun, slew_rate_degps: float,
                        hold_fraction: float = 0.02) -> dict:
    """Follow ``run``'s commands with azimuths limited to ``slew_rate_degps`` (thrust
    follows at once), with the DP station's thruster model (sim.dp.vessel.ThrusterBank:
    an azimuth holds while its thrust is below ``hold_fraction`` of the largest
    commanded thrust); the force error this costs, against the commanded tau."""
    limited = ThrusterLayout(tuple(replace(t, slew_rate_max=np.radians(slew_rate_degps),
                                           thrust_rate_max=np.inf, thrust_max=np.inf)
                                   for t in layout.thrusters), layout.name)
    bank = ThrusterBank(limited, thrust_max=float(run.thrust.max()) or 1.0,
                        hold_fraction=hold_fraction)
    bank.angle = np.radians(run.angle_deg[0])
    bank.thrust = run.thrust[0].copy()
    dt = np.diff(run.t)
    actual = np.empty_like(run.angle_deg)
    actual[0] = run.angle_deg[0]
    delivered = np.empty((len(run.t), 3))
    delivered[0] = bank.force()
    at_limit = 0
    for k in range(1, len(run.t)):
        bank.follow(run.thrust[k], np.radians(run.angle_deg[k]), dt[k - 1])
        at_limit += int(bank.at_slew_limit.sum())
        actual[k] = np.degrees(bank.angle)
        delivered[k] = bank.force()                              # (28) at the actual azimuths
    commanded = run.T_ex @ layout.A.T
    err = np.linalg.norm(delivered - commanded, axis=1)
    return {"slew_rate_degps": slew_rate_degps, "rms_force_error": float(np.sqrt(np.mean(err**2))),
            "max_force_error": float(err.max()),
            "time_at_slew_limit_s": float(at_limit * np.mean(dt) / layout.n),
            "actual_angle_deg": actual, "delivered": delivered}


def face_samples(n_per_face: int, rng: np.random.Generator) -> np.ndarray:
    """Uniform random points on the six faces of max(|X|, |Y|, |N|) = 1 (24)."""
    pts = rng.uniform(-1, 1, (6 * n_per_face, 3))
    for f in range(6):
        sl = slice(f * n_per_face, (f + 1) * n_per_face)
        pts[sl, f % 3] = 1.0 if f < 3 else -1.0
    return pts


def count_regions_by_sampling(layout: ThrusterLayout, n_per_face: int = 3000,
                              seed: int = 0) -> set[tuple[int, ...]]:
    """Distinct active sets (rows with a positive multiplier) of the online QP at random
    points on the cube faces: the independent count of regions."""
    qp = QPAllocator(layout)
    sets = set()
    for tau in face_samples(n_per_face, np.random.default_rng(seed)):
        sol = qp.solve_c(tau)
        if sol is None:
            continue
        lam = sol[1]
        sets.add(tuple(int(i) for i in np.flatnonzero(lam > 1e-10)))
    return sets


def compare_allocators(base: ThrusterLayout, slew_rate_degps: float,
                       sectors_deg=COMPARED_SECTORS) -> list[dict]:
    """The paper's comparison on the designed command series: conventional and
    explicit allocation at each sector, their J (25), slew demand, largest sector
    angle, angle travel and a rate-limited follower at ``slew_rate_degps``. Each row
    also carries its ``run`` (for plots)."""
    import math

    t, taus = command_series()
    methods = [("conventional", base, ConventionalAllocator(base))] + [
        (f"explicit {deg:g} deg", base.with_theta_max(math.radians(deg)),
         ExplicitAllocator.build(base.with_theta_max(math.radians(deg)))) for deg in sectors_deg]
    rows = []
    for label, layout, alloc in methods:
        run = run_method(label, alloc, t, taus)
        follow = follow_rate_limited(layout, run, slew_rate_degps)
        rows.append({"method": label, "J": run.thrust_cost,
                     "max_slew_demand_degps": run.max_slew_degps(),
                     "max_abs_theta_deg": run.max_abs_theta_deg(layout).tolist(),
                     "angle_travel_deg": run.angle_travel_deg().tolist(),
                     "follower_slew_degps": slew_rate_degps,
                     "follower_rms_force_error": follow["rms_force_error"],
                     "follower_time_at_slew_limit_s": follow["time_at_slew_limit_s"],
                     "run": run})
    return rows
