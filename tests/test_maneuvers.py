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
    p = run_cli("maneuver", "all", "--ship", "D25-0", "--json")      # stable, 150 m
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


# ------------------------------------------------------- one L/V per ship (issue 35)
def test_a_ship_has_one_l_over_v_for_its_dynamics_maneuvers_and_criteria():
    """E50-5 and D50-5 have the same K', T', alpha' and L/V of the name (Tables 2.3,
    4.1): their maneuvers in ship lengths must agree. E50's time constants were made
    dimensional with L/V = 50 s while its lengths used Table 4.2's 300 m / 7.03 m/s =
    42.7 s, so its advance came out 3.16 L against 2.71 L."""
    import tomllib

    from shiphandling.shipdata.ships import PRESET_FILE

    for table in tomllib.loads(PRESET_FILE.read_text())["ship"]:
        if "L_over_V" in table:
            ship = load_ship(table["name"])
            assert ship.L_over_V == pytest.approx(table["L_over_V"], rel=1e-12), ship.name
            assert ship.T2 == pytest.approx(table["T2_nd"] * ship.L_over_V, rel=1e-12)
    e50, d50 = load_ship("E50-5"), load_ship("D50-5")
    te, td = maneuvers.turning_circle([e50, d50], 35.0)
    assert te.summary()["advance_L"] == pytest.approx(td.summary()["advance_L"], rel=1e-9)
    assert te.summary()["tactical_diameter_L"] == pytest.approx(
        td.summary()["tactical_diameter_L"], rel=1e-9)
    z = maneuvers.zigzag([e50], 10.0)[0]
    reach = {r["criterion"]: r for r in imo_criteria(e50, z, z, te)}["initial turning"]
    assert reach["value"] == pytest.approx(z.initial_turning_time_s / e50.L_over_V)
    # the disturbance keeps Table 4.2's speed, which the logs were made with
    assert e50.V == pytest.approx(6.0) and e50.disturbance_speed == 7.03


def test_a_ship_file_with_two_l_over_v_is_refused(tmp_path):
    from shiphandling.sim.ship import ShipParamError

    f = tmp_path / "two.toml"
    f.write_text('[[ship]]\nname = "X50"\nK_nd = -1.3\nT1_nd = -2.6\nT2_nd = 0.35\n'
                 'T3_nd = 0.6\nalpha_nd_deg = -0.00352\nL_over_V = 50.0\nTE = 2.5\n'
                 'rate_max_degps = 3.0\nL = 300.0\nV = 7.03\n')
    with pytest.raises(ShipParamError, match="one L/V.*V_disturbance = 7.03"):
        load_ship(str(f))
    p = run_cli("maneuver", "zigzag", "--ship", str(f))
    assert p.returncode == 2 and "one L/V" in p.stderr and "Traceback" not in p.stderr
    f.write_text(f.read_text().replace("V = 7.03", "V_disturbance = 7.03"))
    ship = load_ship(str(f))
    assert (ship.V, ship.V_disturbance, ship.L_over_V) == (6.0, 7.03, 50.0)


def test_a_trial_recorded_before_v_disturbance_still_counts_as_done(tmp_path):
    """A study begun before the change recorded E50's ship with V = 7.03 and no
    V_disturbance; resuming it must not call its complete trials changed."""
    from helpers import write_protocol

    from shiphandling.experiments.trial_run import run_trial
    from shiphandling.experiments.protocol import load_protocol

    proto = write_protocol(tmp_path / "p.toml", '[[block.trial]]\nname = "a"\nship = "E50-20"'
                           '\nsea = "heavy"\nduration_s = 30.0\nrun_in_s = 5.0\n')
    spec = load_protocol(proto).trials_for("P001")[0]
    assert run_trial(spec, tmp_path / "s")["status"] == "complete"
    sidecar = tmp_path / "s" / spec.key / "trial.json"
    meta = json.loads(sidecar.read_text())
    ship = meta["spec"]["ship"]
    ship["V"] = ship.pop("V_disturbance")            # as written before the change
    sidecar.write_text(json.dumps(meta))
    again = run_trial(spec, tmp_path / "s")
    assert again["skipped"] is True and again["status"] == "complete"
    ship["V"] = 7.5                                   # another speed is another spec
    sidecar.write_text(json.dumps(meta))
    from shiphandling.experiments.lifecycle import SpecChanged
    with pytest.raises(SpecChanged):
        run_trial(spec, tmp_path / "s")


# ------------------------------------------------------------- IMO scope (issue 35)
def test_the_imo_standard_is_not_applied_under_100_m_and_single_maneuvers_get_a_verdict():
    short, long_ = load_ship("E10-10"), load_ship("A10-10")
    z = maneuvers.zigzag([short], 10.0)[0]
    turn = maneuvers.turning_circle([short], 35.0)[0]
    rows = imo_criteria(short, z, z, turn)
    assert all(r["passed"] is None for r in rows)
    assert {r["would_pass"] for r in rows if r["criterion"] == "10/10 first overshoot"} == {False}
    p = run_cli("maneuver", "all", "--ship", "E10-10", "--json", "--quiet")
    row = json.loads(p.stdout)[0]
    assert row["imo_applies"] is False and row["imo_passed"] is None
    assert "100 m" in row["imo_note"] and row["imo_verdict"].startswith("not applicable")
    p = run_cli("maneuver", "zigzag", "--ship", long_.name)
    assert "IMO MSC.137(76): fail: 10/10 first overshoot" in p.stdout, p.stdout
    p = run_cli("maneuver", "turning", "--ship", long_.name, "--json")
    out = json.loads(p.stdout)
    assert [r["criterion"] for r in out["imo"]] == ["advance", "tactical diameter"]
    assert out["imo_verdict"] == "fail: tactical diameter"     # 5.21 L > 5 L
    p = run_cli("maneuver", "zigzag", "--ship", long_.name, "--angle", "15")
    assert "IMO" not in p.stdout                       # the standard sets no 15/15 limit


# ------------------------------------------------- outputs a user asks for (issue 35)
def test_maneuver_outputs_histories_figures_and_says_what_it_could_not_read(tmp_path):
    p = run_cli("maneuver", "all", "--plot", tmp_path / "all.png")
    assert p.returncode == 2 and "--ship" in p.stderr and not list(tmp_path.iterdir())
    p = run_cli("maneuver", "all", "--ship", "A10-10", "--plot", tmp_path / "a.png",
                "--csv", tmp_path / "h", "--quiet")
    assert p.returncode == 0, p.stderr
    pngs = sorted(f.name for f in tmp_path.glob("a-*.png"))
    assert pngs == sorted(f"a-{m}.png" for m in ("zigzag_10", "zigzag_20", "turning",
                                                  "reverse_spiral", "pull_out"))
    import pandas as pd

    zz = pd.read_csv(tmp_path / "h" / "A10-10-zigzag_10.csv")
    assert list(zz.columns) == ["t_s", "heading_deg", "rudder_deg", "yaw_rate_degps"]
    assert zz.heading_deg.max() == pytest.approx(10.0 + 24.38, abs=0.05)
    turn = pd.read_csv(tmp_path / "h" / "A10-10-turning.csv")
    assert {"x_m", "y_m", "yaw_rate_degps"} <= set(turn.columns)
    p = run_cli("maneuver", "zigzag", "--ship", "A10-20", "--json", "--histories")
    out = json.loads(p.stdout)
    assert out["first_overshoot_deg"] is None and "never checked" in out["unchecked"]
    assert len(out["histories"]["t_s"]) == len(out["histories"]["heading_deg"]) > 100
    p = run_cli("maneuver", "zigzag", "--ship", "A10-20")
    assert "nan" not in p.stdout and "first_overshoot_deg not reached" in p.stdout
    p = run_cli("maneuver", "spiral", "--ship", "A10-10", "--angle", "5", "--step", "2.5")
    assert "loop_width_deg not read" in p.stdout and "stayed inside the loop" in p.stdout
    p = run_cli("ships", "A10-10", "--json")
    row = json.loads(p.stdout)[0]
    assert (row["rate_max_degps"], row["rudder_max_deg"], row["pumps"]) == (3.0, 35.0, 1)


def test_maneuver_all_shows_progress(tmp_path):
    import os
    import subprocess
    import sys

    from helpers import ROOT

    env = dict(os.environ, SHIPHANDLING_PROGRESS="1")
    p = subprocess.run([sys.executable, "main.py", "maneuver", "all", "--ship", "S10-0"],
                       cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0 and "5/5 ship-maneuvers" in p.stderr, p.stderr


# ------------------------------------------------------------ numerics (issue 35)
@pytest.mark.parametrize("name", ["D5-5'", "E5-10"])
def test_the_execute_is_not_late_by_a_step(name):
    """The rudder reversed at the end of the step in which the heading crossed the
    execute: overshoots 0.14-0.24 deg high on these fast ships at dt = 0.05 s. Against
    a 25 x finer step they now agree within 0.005 deg."""
    ship = load_ship(name)
    coarse, fine = maneuvers.zigzag([ship], 10.0)[0], maneuvers.zigzag([ship], 10.0, dt=0.002)[0]
    assert coarse.first_overshoot_deg == pytest.approx(fine.first_overshoot_deg, abs=0.005)
    assert coarse.second_overshoot_deg == pytest.approx(fine.second_overshoot_deg, abs=0.005)
    assert coarse.initial_turning_time_s == pytest.approx(fine.initial_turning_time_s, abs=0.005)


def test_a_steering_gear_too_fast_for_the_step_is_refused_with_the_way_out(tmp_path):
    """TE = 0.01 s at dt = 0.05 s: RK4 on the lag is unstable below dt / 2.785 (the
    rudder oscillated and grew). Refused with a message naming TE = 0; a TE just inside
    the limit still runs, bit for bit as before, and stays bounded."""
    from dataclasses import replace

    from shiphandling.sim.core import RK4_LAG_LIMIT, BatchSimulation, Simulation
    from shiphandling.sim.ship import ShipParamError

    base = load_ship("A10-10")
    fast = replace(base, TE=0.01)
    for make in (lambda: Simulation(fast), lambda: BatchSimulation([fast, base])):
        with pytest.raises(ShipParamError, match="TE = 0 for an ideal"):
            make()
    ok = replace(base, TE=1.05 * 0.05 / RK4_LAG_LIMIT)
    sim = Simulation(ok)
    rudder = [sim.step(math.radians(10)).delta for _ in range(200)]
    assert max(abs(r) for r in rudder) <= math.radians(10) * 1.05
    f = tmp_path / "fast.toml"
    f.write_text('[[ship]]\nname = "fast"\nK = -0.104\nT1 = -26.3\nT2 = 3.2\nT3 = 8.0\n'
                 'loop_width_deg = 10.0\nTE = 0.01\nrate_max_degps = 3.0\n')
    p = run_cli("maneuver", "zigzag", "--ship", str(f))
    assert p.returncode == 2 and "TE = 0 for an ideal" in p.stderr and "Traceback" not in p.stderr
