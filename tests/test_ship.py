"""Ship parameters, presets and the spiral-loop relation of (AII.1)."""
import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from shiphandling.shipdata.ships import load_ship, preset_names, ship_from_table, steering_gears
from shiphandling.sim.ship import ShipParamError, ShipParams, alpha_from_loop_width, loop_width
from shiphandling.sim.units import DEG

# Table 4.1: loop width (deg), K', alpha' (deg^-2), as printed in the seed.
TABLE_4_1 = [(5, -2.24, -0.00470), (10, -1.30, -0.00352), (15, -0.93, -0.00305),
             (20, -0.73, -0.00282), (25, -0.60, -0.00265)]


def base(**kw):
    d = dict(name="t", K=-0.13, T1=-26.0, T2=3.5, T3=6.0, alpha=-1.0, TE=2.5,
             rate_max=3 * DEG, L=50.0, V=5.0)
    d.update(kw)
    return d


@pytest.mark.parametrize("width_deg,K_nd,alpha_nd", TABLE_4_1)
@pytest.mark.parametrize("L_over_V", [5.0, 10.0, 25.0, 50.0])
def test_table_4_1_loop_widths(width_deg, K_nd, alpha_nd, L_over_V):
    ship = ShipParams.from_nondimensional(
        "E", K_nd=K_nd, T1_nd=2 * K_nd, T2_nd=0.35, T3_nd=0.6, alpha_nd_deg=alpha_nd,
        L_over_V=L_over_V, TE=2.5, rate_max=3 * DEG)
    assert abs(loop_width(ship.K, ship.alpha) / DEG - width_deg) < 0.2


@given(K=st.floats(-1.0, -1e-3), width=st.floats(0.1 * DEG, 40 * DEG))
def test_alpha_from_loop_width_inverts_loop_width(K, width):
    assert math.isclose(loop_width(K, alpha_from_loop_width(K, width)), width, rel_tol=1e-9)


def test_loop_width_steady_turn_turning_point():
    """delta(r) = (r + alpha r^3)/K has its extremum at the half-width (AII.1)."""
    K, alpha = -0.13, -5000.0
    rs = [i * 1e-7 for i in range(1, 140000)]   # up to where delta returns to 0
    half = max(abs((r + alpha * r**3) / K) for r in rs)
    assert math.isclose(2 * half, loop_width(K, alpha), rel_tol=1e-6)


def test_nondimensional_scaling():
    s = ShipParams.from_nondimensional("x", K_nd=-1.3, T1_nd=-2.6, T2_nd=0.35, T3_nd=0.6,
                                       alpha_nd_deg=-0.00352, L_over_V=10.0, TE=2.5,
                                       rate_max=3 * DEG, L=50.0)
    assert s.K == pytest.approx(-0.13) and s.T1 == pytest.approx(-26.0)
    assert s.T2 == pytest.approx(3.5) and s.V == pytest.approx(5.0)
    assert s.alpha == pytest.approx(-0.00352 * (180 / math.pi) ** 2 * 100)


def test_two_pumps_halve_te_double_rate():
    s = ShipParams(**base()).with_pumps(2)
    assert s.TE_eff == 1.25 and s.rate_max_eff == pytest.approx(6 * DEG)
    d5 = load_ship("D5-5'")
    assert d5.TE_eff == 1.25 and d5.rate_max_eff / DEG == pytest.approx(6.0)


@pytest.mark.parametrize("field,value,needle", [
    ("T2", 0.0, "'T2'"), ("T2", -1.0, "'T2'"), ("TE", -0.1, "'TE'"),
    ("K", float("nan"), "'K'"), ("T3", float("inf"), "'T3'"), ("pumps", 3, "'pumps'"),
])
def test_validation_names_the_field(field, value, needle):
    with pytest.raises(ShipParamError, match=needle):
        ShipParams(**base(**{field: value}))


def test_missing_field_in_table_is_named():
    with pytest.raises(ShipParamError, match="T2"):
        ship_from_table({"name": "x", "K": -0.1, "T1": -20.0, "T3": 5.0, "alpha": 0.0,
                         "TE": 2.5, "rate_max_degps": 3.0})


def test_unknown_field_in_table_is_named():
    with pytest.raises(ShipParamError, match="Kp"):
        ship_from_table({"name": "x", "K": -0.1, "Kp": 1.0})


def test_unknown_preset_lists_known_names():
    with pytest.raises(ShipParamError) as exc:
        load_ship("E10-99")
    assert "E10-99" in str(exc.value) and "E10-10" in str(exc.value)


def test_presets_cover_the_seed_tables():
    names = set(preset_names())
    for n in ["A10-4", "A40-20", "D5-5", "D5-5'", "D10-25", "D50-25", "E5-5", "E10-10",
              "E25-20", "E50-25"]:
        assert n in names
    stable = [load_ship(n) for n in names if not load_ship(n).course_unstable]
    assert len(stable) >= 2
    assert len(steering_gears()) == 8


def test_user_ship_file(tmp_path):
    f = tmp_path / "myship.toml"
    f.write_text('[[ship]]\nname = "mine"\nK_nd = -1.3\nT1_nd = -2.6\nT2_nd = 0.35\n'
                 'T3_nd = 0.6\nloop_width_deg = 10.0\nL_over_V = 10.0\nTE = 2.5\n'
                 'rate_max_degps = 3.0\n')
    s = load_ship(str(f))
    assert s.name == "mine"
    assert loop_width(s.K, s.alpha) / DEG == pytest.approx(10.0)
    assert load_ship(f"{f}#mine") == s
