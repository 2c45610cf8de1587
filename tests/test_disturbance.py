"""Yaw-rate disturbance (4.19) and its time series: Welch vs target, seeds, multisine."""
import numpy as np
import pytest

from shiphandling.analysis.helmsman.cross_spectra import compare_band_powers, psd
from shiphandling.shipdata.seas import load_sea
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.disturbance import (
    design_multisine,
    multisine_series,
    random_phase_series,
    yaw_disturbance_spectrum,
)
from shiphandling.sim.sea import SeaStateError
from shiphandling.sim.sea_spectra import SpectrumError, TabulatedRAO, default_yaw_rao
from shiphandling.sim.units import DEG

CASES = [("E10-10", "standard"), ("E10-10", "standard-120"), ("A40-10", "heavy"),
         ("E50-25", "wind-only"), ("D5-10", "heavy")]


@pytest.mark.parametrize("ship,sea", CASES)
def test_welch_matches_target_and_variance(ship, sea):
    s = yaw_disturbance_spectrum(load_ship(ship), load_sea(sea))
    x = random_phase_series(s, 10 * 3600, 0.05, np.random.default_rng(11))
    assert np.var(x) == pytest.approx(s.variance(), rel=0.05)
    w, P = psd(x, 0.05, nperseg=2**15)
    cmp = compare_band_powers(w, P, s.omega, s.total, s.power_band(0.95), n_bands=5,
                              guard=4 * (w[1] - w[0]))
    assert cmp.worst_error < 0.10, cmp.ratio


def test_same_seed_same_series_different_seeds_uncorrelated():
    s = yaw_disturbance_spectrum(load_ship("A10-10"), load_sea("heavy"))
    a = random_phase_series(s, 1200, 0.05, np.random.default_rng(5))
    b = random_phase_series(s, 1200, 0.05, np.random.default_rng(5))
    assert np.array_equal(a, b)
    # Two independent random-phase sums have correlation rho = sum_k p_k cos(dphi_k),
    # p_k = line power fractions: mean 0 and variance sum(p_k^2)/2.
    p = np.abs(np.fft.rfft(a)) ** 2
    p /= p.sum()
    sd = np.sqrt(np.sum(p**2) / 2)
    rho = np.array([np.corrcoef(a, random_phase_series(s, 1200, 0.05, np.random.default_rng(k)))[0, 1]
                    for k in range(100, 160)])
    assert abs(rho.mean()) < 4 * sd / np.sqrt(rho.size)
    assert np.sqrt(np.mean(rho**2)) == pytest.approx(sd, rel=0.35)


def test_batch_of_series_rows_are_independent_with_the_same_spectrum():
    s = yaw_disturbance_spectrum(load_ship("E10-10"), load_sea("standard-120"))
    X = random_phase_series(s, 1200, 0.05, np.random.default_rng(0), n_series=20)
    assert X.shape == (20, 24000)
    np.testing.assert_allclose(X.var(axis=1), s.variance(), rtol=0.02)


def test_wind_part_vanishes_without_wind_and_wave_part_without_waves():
    ship = load_ship("E10-10")
    assert yaw_disturbance_spectrum(ship, load_sea("waves-only")).variance("wind") == 0
    assert yaw_disturbance_spectrum(ship, load_sea("wind-only")).variance("wave") == 0
    calm = yaw_disturbance_spectrum(ship, load_sea("calm"))
    assert calm.variance() == 0
    with pytest.raises(SpectrumError, match="calm"):
        calm.power_band()


def test_multisine_design():
    s = yaw_disturbance_spectrum(load_ship("A10-10"), load_sea("heavy"))
    T = 600.0
    m = design_multisine(s, T, band=(0.01, 1.0))
    base = 2 * np.pi / T
    assert all(all(k % p for p in range(2, k)) for k in m.lines)   # prime multiples
    assert m.frequencies.min() >= 0.01 and m.frequencies.max() <= 1.0
    assert m.frequencies.min() < 2 * base + 1e-12 and m.frequencies.max() > 0.9
    x = multisine_series(m, T, 0.05)
    X = np.fft.rfft(x)
    excited = np.zeros(X.size, bool)
    excited[list(m.lines)] = True
    assert np.max(np.abs(X[~excited])) < 1e-9 * np.max(np.abs(X))
    in_band = s.band_powers([0.01, 1.0])[0]
    assert np.var(x) == pytest.approx(in_band, rel=1e-6)
    assert m.crest_factor < 2.2
    assert np.max(np.abs(x)) / np.std(x) == pytest.approx(m.crest_factor, rel=1e-6)
    # the analysis window after a run-in of 120 s is exactly one period
    y = multisine_series(m, T + 120, 0.05, start_s=-120)
    np.testing.assert_allclose(y[2400:], x, atol=1e-12 * np.max(np.abs(x)))


def test_multisine_prime_lines_avoid_harmonics():
    s = yaw_disturbance_spectrum(load_ship("A10-10"), load_sea("heavy"))
    lines = set(design_multisine(s, 600.0).lines)
    for k in lines:
        assert not any(h in lines for h in (2 * k, 3 * k))


def test_user_sea_state_file_and_tabulated_rao(tmp_path):
    sea = load_sea("examples/sea_moderate.toml")
    assert sea.name == "moderate-beam" and sea.chi == pytest.approx(90 * DEG)
    ship = load_ship("E10-10")
    ref = yaw_disturbance_spectrum(ship, sea)
    w = np.linspace(0.0, 6.0, 3001)
    rao = default_yaw_rao(w, ship.L, sea.chi, sea.C_psi)
    csv = tmp_path / "rao.csv"
    csv.write_text("omega_radps,psi_per_zeta_radpm\n" +
                   "\n".join(f"{a},{b}" for a, b in zip(w, rao)))
    f = tmp_path / "sea.toml"
    f.write_text('[[sea]]\nname = "tab"\nwind_mps = 7.0\nwave_height_m = 1.2\n'
                 f'wave_period_s = 4.5\nencounter_deg = 90.0\nrao_file = "{csv}"\n')
    tab = yaw_disturbance_spectrum(ship, load_sea(str(f)))
    assert tab.variance("wave") == pytest.approx(ref.variance("wave"), rel=1e-3)
    with pytest.raises(SpectrumError):
        TabulatedRAO((1.0,), (1.0,))


@pytest.mark.parametrize("body,needle", [
    ('wind_mps = 5.0\nwave_height_m = -1.0\nwave_period_s = 5.0\nencounter_deg = 30.0', "wave_height_m"),
    ('wind_mps = 5.0\nwave_height_m = 1.0\nwave_period_s = 0.0\nencounter_deg = 30.0', "wave_period_s"),
    ('wind_mps = -5.0\nwave_height_m = 1.0\nwave_period_s = 5.0\nencounter_deg = 30.0', "wind_mps"),
    ('wind_mps = 5.0\nwave_height_m = 1.0\nencounter_deg = 30.0', "wave_period_s"),
    ('wind_mps = 5.0\nwave_height_m = 1.0\nwave_period_s = 5.0\nencounter = 30.0', "encounter"),
])
def test_bad_sea_state_files(tmp_path, body, needle):
    f = tmp_path / "bad.toml"
    f.write_text(f'[[sea]]\nname = "bad"\n{body}\n')
    with pytest.raises(SeaStateError, match=needle):
        load_sea(str(f))


def test_unknown_sea_name_lists_known():
    with pytest.raises(SeaStateError, match="standard"):
        load_sea("typhoon")


def test_empty_band_is_refused():
    s = yaw_disturbance_spectrum(load_ship("E10-10"), load_sea("standard"))
    with pytest.raises(SpectrumError, match="band"):
        design_multisine(s, 600.0, band=(0.5, 0.5))
    with pytest.raises(SpectrumError, match="band"):
        yaw_disturbance_spectrum(load_ship("E10-10"), load_sea("standard"), omega_max=0.0)
