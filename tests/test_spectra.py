"""Disturbance spectra (AIII.1), (AIII.3), encounter frequency (4.8)-(4.9) and
apparent wind (4.11) against analytic results and Table 4.2."""
import math

import numpy as np
import pytest
from scipy import integrate

from shiphandling.sim import sea_spectra as spectra
from shiphandling.sim.units import DEG


def test_issc_variance_is_h_squared_over_16_and_peak():
    H, T = 2.13, 5.6
    m0, _ = integrate.quad(spectra.issc_wave_spectrum, 0, np.inf, args=(H, T), limit=200)
    assert m0 == pytest.approx(H**2 / 16, rel=1e-3)
    w = np.linspace(0.01, 5, 200001)
    wp = w[np.argmax(spectra.issc_wave_spectrum(w, H, T))]
    assert wp == pytest.approx((4 * 0.44 / 5) ** 0.25 * 2 * np.pi / T, rel=1e-4)
    m1, _ = integrate.quad(lambda x: x * spectra.issc_wave_spectrum(x, H, T), 0, np.inf, limit=200)
    assert 2 * np.pi * m0 / m1 == pytest.approx(T, rel=2e-3)   # T_v is the mean period


def test_davenport_variance_is_6kU2():
    for U, k in [(10.0, 0.003), (16.0, 0.005)]:
        f = lambda lw: spectra.davenport_gust_spectrum(np.exp(lw), U, k) * np.exp(lw)  # noqa
        var, _ = integrate.quad(f, -20, 12, limit=400)
        assert var == pytest.approx(6 * k * U**2, rel=1e-3)


def test_davenport_matches_aiii2_in_hz():
    U, k, n = 10.0, 0.003, 0.02
    x = 1200 * n / U
    nS_over = 4.0 * x**2 / (1 + x**2) ** (4 / 3)           # (AIII.2)
    S_hz = nS_over * k * U**2 / n
    assert spectra.davenport_gust_spectrum(2 * np.pi * n, U, k) == pytest.approx(S_hz / (2 * np.pi))


@pytest.mark.parametrize("chi_deg", [120.0, 180.0, 90.0, 30.0, 0.0])
def test_encounter_spectrum_preserves_variance(chi_deg):
    H, T, V, chi = 2.13, 5.6, 7.0, chi_deg * DEG
    S = lambda w: spectra.issc_wave_spectrum(w, H, T)  # noqa: E731
    w_fine = np.arange(1, 60001) * 1e-4                 # waves up to 6 rad/s
    grid = np.arange(0, 40001) * 1e-3                  # |omega_e| up to 40 rad/s
    dep = spectra.deposit_encountered(w_fine, S(w_fine), V, chi, grid)
    below_6 = integrate.quad(S, 0, 6.0, limit=200)[0]
    assert dep.sum() * 1e-3 == pytest.approx(below_6, rel=1e-3)
    c = V * math.cos(chi) / spectra.G
    breaks = [1 / (4 * c)] if c > 0 else []           # the fold of a following sea
    pieces = sorted([0.0, 0.5, 2.0, 5.0, *breaks, 40.0])
    total = sum(integrate.quad(lambda we: spectra.encounter_spectrum(we, S, V, chi),
                               a, b, limit=400)[0] for a, b in zip(pieces[:-1], pieces[1:]))
    assert total == pytest.approx(H**2 / 16, rel=3e-3)


def test_head_sea_encounter_matches_jacobian_formula():
    """(4.8) pointwise where the map does not fold."""
    H, T, V, chi = 2.13, 5.6, 7.0, 150 * DEG
    S = lambda w: spectra.issc_wave_spectrum(w, H, T)  # noqa: E731
    w = np.array([0.5, 0.8, 1.2])
    we = spectra.encounter_frequency(w, V, chi)
    expect = S(w) / (1 - 2 * w * V * math.cos(chi) / spectra.G)
    np.testing.assert_allclose(spectra.encounter_spectrum(we, S, V, chi), expect, rtol=1e-10)


# Table 4.2 rows: ship V (m/s), gamma_T (deg), U_A (m/s), gamma_A (deg); U_T = 10 m/s.
TABLE_4_2 = [("E5", 9.96, -150, 5.17, -75.5), ("E5", 9.96, -60, 17.29, -30.1),
             ("E10", 5.09, -150, 6.14, -125.5), ("E10", 5.09, -60, 13.30, -40.6),
             ("E25", 7.97, -150, 5.05, -97.9),
             ("E50", 7.03, -150, 5.26, -108.1), ("E50", 7.03, -60, 14.82, -35.8)]


@pytest.mark.parametrize("ship,V,gT,UA,gA", TABLE_4_2)
def test_apparent_wind_reproduces_table_4_2(ship, V, gT, UA, gA):
    U, g = spectra.apparent_wind(V, 10.0, gT * DEG)
    assert U == pytest.approx(UA, abs=0.01)
    assert g / DEG == pytest.approx(gA, abs=0.1)


def test_table_4_2_e25_head_quartering_row_is_inconsistent():
    """The printed row U_A 14.34, gamma_A -54.9 fits no E-series speed (recorded in sea_states.toml)."""
    U, g = spectra.apparent_wind(7.97, 10.0, -60 * DEG)
    assert abs(U - 14.34) > 1.0 and abs(g / DEG + 54.9) > 10


def test_gust_rudder_spectrum_is_4_18():
    w = np.array([0.01, 0.05])
    f, U, V, gT = 0.4 * DEG, 10.0, 5.09, -150 * DEG
    expect = (2 * f * (U + V * math.cos(gT)) / V**2) ** 2 * spectra.davenport_gust_spectrum(w, U)
    np.testing.assert_allclose(spectra.gust_rudder_spectrum(w, f, U, V, gT), expect)


@pytest.mark.parametrize("call,needle", [
    (lambda: spectra.issc_wave_spectrum(1.0, -1.0, 5.0), "wave height"),
    (lambda: spectra.issc_wave_spectrum(1.0, 2.0, 0.0), "wave period"),
    (lambda: spectra.davenport_gust_spectrum(1.0, -3.0), "wind speed"),
    (lambda: spectra.apparent_wind(0.0, 10.0, 0.0), "ship speed"),
])
def test_bad_inputs_name_the_value(call, needle):
    with pytest.raises(spectra.SpectrumError, match=needle):
        call()


def test_public_functions_state_units():
    units = ("rad/s", "m/s", "deg", "rad", " m", " s", "N")
    for name in spectra.__all__:
        obj = getattr(spectra, name)
        if callable(obj) and not isinstance(obj, type):
            assert any(u in (obj.__doc__ or "") for u in units), name


def test_wind_force_and_moment_4_12_with_stand_in_coefficients():
    cy, cn = spectra.wind_coefficients(90 * DEG)
    assert cy == pytest.approx(0.9) and abs(cn) < 1e-12          # beam wind: no moment
    Y, N = spectra.wind_force_moment(10.0, cy, 0.05, A_S_m2=400.0, L_m=100.0)
    assert Y == pytest.approx(0.5 * 1.225 * 400 * 0.9 * 100)
    assert N == pytest.approx(0.5 * 1.225 * 400 * 100 * 0.05 * 100)
    assert spectra.wind_coefficients(0.0) == (0.0, 0.0)
