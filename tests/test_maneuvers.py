"""Standard maneuvers (issue 22) against analytic references: the spiral loop width of
(AII.1) and Table 4.1, closed-form first-order Nomoto zig-zag and turning circle, the
pull-out residual, the IMO limits, and the command's bad inputs."""
import json
import math

import numpy as np
import pytest
from helpers import run_cli
from scipy.integrate import quad
from scipy.optimize import brentq

from shiphandling.analysis.maneuvering.imo import first_overshoot_limit, imo_criteria, second_overshoot_limit
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim import maneuvers
from shiphandling.sim.ship import ShipParams, loop_width

TABLE_4_1 = {"E10-5": 5.0, "E10-10": 10.0, "E10-15": 15.0, "E10-20": 20.0, "E10-25": 25.0}
"""Loop widths (deg, full width) of the E series, seed Table 4.1."""


@pytest.mark.parametrize("name", ["A10-10", "A40-20", "D5-25", "D25-10", "E10-20", "E50-5"])
def test_reverse_spiral_loop_equals_the_analytic_width(name):
    """Bech's spiral traces K delta = r + alpha r^3; its extremes are 2 delta_c of (AII.1)."""
    ship = load_ship(name)
    width = maneuvers.reverse_spiral(ship).loop_width_deg
    assert width == pytest.approx(math.degrees(loop_width(ship.K, ship.alpha)), abs=0.05)


def test_reverse_spiral_reproduces_table_4_1():
    """Within the rounding of Table 4.1's K' and alpha' (its widths are nominal)."""
    for name, width in TABLE_4_1.items():
        assert maneuvers.reverse_spiral(load_ship(name)).loop_width_deg == pytest.approx(
            width, abs=0.2), name


def test_direct_spiral_shows_the_loop_of_an_unstable_ship_only():
    """Dieudonne's spiral in 1-deg steps: A10-10's loop within one step of 10 deg (the
    fold itself decays critically slowly, so the jump is seen one step late at most);
    the course-stable S10-0 has a single-valued curve."""
    unstable, stable = maneuvers.direct_spiral([load_ship("A10-10"), load_ship("S10-0")],
                                               max_deg=12.0, step_deg=1.0)
    assert 10.0 <= unstable.loop_width_deg <= 11.0
    assert stable.loop_width_deg == 0.0
    assert maneuvers.reverse_spiral(load_ship("S10-0")).loop_width_deg == 0.0
    # on the way down the unstable ship keeps turning to starboard at zero rudder
    down = unstable.rudder_deg[: len(unstable.rudder_deg) // 2 + 1]
    assert unstable.rate_degps[int(np.argmin(np.abs(down)))] > 0


def test_pull_out_residual_is_the_zero_rudder_turn_of_aii_1():
    """Rudder back to midships: r + alpha r^3 = 0, so an unstable ship keeps turning at
    r = (-1/alpha)^(1/2); a stable one settles to 0."""
    a10, s10 = load_ship("A10-10"), load_ship("S10-0")
    unstable, stable = maneuvers.pull_out([a10, s10], 20.0)
    assert unstable.residual_rate_degps == pytest.approx(math.degrees(math.sqrt(-1 / a10.alpha)),
                                                         rel=1e-4)
    assert not unstable.settles and stable.settles and abs(stable.residual_rate_degps) < 1e-3


def _first_order_ship():
    """K/(1 + T s): T3 = T2 cancels the second lag; the gear as fast as the core makes
    it (TE = 0: a lag of one step, 5 ms at the tests' dt = 0.005 s)."""
    return ShipParams(name="nomoto1", K=0.06, T1=20.0, T2=2.0, T3=2.0, alpha=0.0, TE=0.0,
                      rate_max=math.radians(1e5), L=100.0, V=10.0)


def _closed_form_zigzag(K, T, delta, e):
    """First-order Nomoto zig-zag with an ideal rudder: (first, second overshoot deg,
    first and second execute times s). Over each leg with rudder d from (t0, psi0, r0):
    r = K d + (r0 - K d) e^(-(t - t0)/T), psi = psi0 + K d (t - t0) + (r0 - K d) T (1 - e^(-(t - t0)/T))."""
    def leg(t0, psi0, r0, d):
        psi = lambda t: psi0 + K * d * (t - t0) + (r0 - K * d) * T * (1 - math.exp(-(t - t0) / T))  # noqa: E731
        rate = lambda t: K * d + (r0 - K * d) * math.exp(-(t - t0) / T)  # noqa: E731
        return psi, rate
    psi, rate = leg(0.0, 0.0, 0.0, delta)
    t1 = brentq(lambda t: psi(t) - e, 1e-6, 1e4)
    psi, rate = leg(t1, e, rate(t1), -delta)
    t_peak = t1 + T * math.log((-K * delta - rate(t1)) / (-K * delta))
    over1 = psi(t_peak) - e
    t2 = brentq(lambda t: psi(t) + e, t_peak, 1e4)
    psi, rate = leg(t2, -e, rate(t2), delta)
    t_peak2 = t2 + T * math.log((K * delta - rate(t2)) / (K * delta))
    over2 = -psi(t_peak2) - e
    return math.degrees(over1), math.degrees(over2), t1, t2


@pytest.mark.parametrize("angle", [10.0, 20.0])
def test_zigzag_of_a_first_order_nomoto_ship_matches_the_closed_form(angle):
    ship = _first_order_ship()
    z = maneuvers.zigzag([ship], angle, dt=0.005)[0]
    o1, o2, t1, t2 = _closed_form_zigzag(ship.K, ship.T1, math.radians(angle), math.radians(angle))
    assert z.checked
    assert z.first_overshoot_deg == pytest.approx(o1, abs=0.02)
    assert z.second_overshoot_deg == pytest.approx(o2, abs=0.02)
    # each execute is seen at the end of the step that crosses it and the gear lags a
    # step: at most 2 dt = 0.01 s late per execute
    assert z.initial_turning_time_s == pytest.approx(t1, abs=0.011)
    assert z.time_to_second_execute_s == pytest.approx(t2, abs=0.022)


def test_turning_circle_of_a_first_order_nomoto_ship_matches_quadrature():
    """psi(t) = K d (t - T (1 - e^(-t/T))); the track is V (cos psi, sin psi) integrated
    (scipy quad); steady diameter 2 V / (K d)."""
    ship = _first_order_ship()
    d = math.radians(20.0)
    tc = maneuvers.turning_circle([ship], 20.0, dt=0.005, turn_deg=240.0)[0]
    K, T, V = ship.K, ship.T1, ship.V
    psi = lambda t: K * d * (t - T * (1 - math.exp(-t / T)))  # noqa: E731
    t90 = brentq(lambda t: psi(t) - math.pi / 2, 1e-6, 1e4)
    t180 = brentq(lambda t: psi(t) - math.pi, 1e-6, 1e4)
    assert tc.advance_m == pytest.approx(quad(lambda t: V * math.cos(psi(t)), 0, t90)[0], abs=0.1)
    assert tc.transfer_m == pytest.approx(quad(lambda t: V * math.sin(psi(t)), 0, t90)[0], abs=0.1)
    assert tc.tactical_diameter_m == pytest.approx(
        quad(lambda t: V * math.sin(psi(t)), 0, t180)[0], abs=0.1)
    assert tc.steady_diameter_m == pytest.approx(2 * V / (K * d), rel=1e-3)


def test_imo_limits_follow_l_over_v_and_an_unchecked_swing_fails():
    """MSC.137(76): first overshoot 10 deg under L/V 10 s, 20 deg from 30 s, 5 + L/V/2
    between; second overshoot 25, 40, 17.5 + 0.75 L/V."""
    assert [first_overshoot_limit(v) for v in (5, 10, 20, 30, 40)] == [10, 10, 15, 20, 20]
    assert [second_overshoot_limit(v) for v in (5, 10, 20, 30, 40)] == [25, 25, 32.5, 40, 40]
    ship = load_ship("A10-20")                 # loop 20 deg: 10 deg of rudder cannot check it
    zz10, zz20 = maneuvers.zigzag([ship], 10.0)[0], maneuvers.zigzag([ship], 20.0)[0]
    turn = maneuvers.turning_circle([ship], 35.0)[0]
    rows = {r["criterion"]: r for r in imo_criteria(ship, zz10, zz20, turn)}
    assert not zz10.checked and rows["10/10 first overshoot"]["passed"] is False
    assert rows["20/20 first overshoot"]["passed"] == (zz20.first_overshoot_deg <= 25)
    assert rows["tactical diameter"]["value"] == pytest.approx(turn.tactical_diameter_m / ship.L)
    assert rows["stopping (track reach)"]["passed"] is None


def test_maneuver_command(tmp_path):
    p = run_cli("maneuver", "zigzag", "--ship", "A10-10", "--json", "--plot", tmp_path / "z.png")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout[: p.stdout.rindex("}") + 1])
    assert out["first_overshoot_deg"] > 0 and out["checked"] is True
    assert (tmp_path / "z.png").read_bytes()[:4] == b"\x89PNG"
    p = run_cli("maneuver", "all", "--ship", "S10-0", "--json")
    row = json.loads(p.stdout)[0]
    assert row["loop_width_reverse_spiral_deg"] == 0.0 and row["imo_passed"] is True
    for args, needle in ((["zigzag", "--ship", "Z9"], "unknown ship 'Z9'"),
                         (["zigzag", "--ship", "A10-10", "--angle", "50"], "(0, 35] deg"),
                         (["turning", "--ship", "A10-10", "--angle", "nan"], "must be finite"),
                         (["spiral", "--ship", "A10-10", "--step", "-1"], "must be > 0"),
                         (["pullout"], "needs --ship")):
        bad = run_cli("maneuver", *args)
        assert bad.returncode == 2 and needle in bad.stderr, (args, bad.stderr)
        assert "Traceback" not in bad.stderr
