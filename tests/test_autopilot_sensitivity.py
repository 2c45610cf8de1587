"""Where the autopilot findings hold (issue 20 item 4): the map minimum against the
stand-ins, and the named calibrated sea state."""

from __future__ import annotations

from helpers import run_cli

from shiphandling.analysis.autopilot.sensitivity import SEED_MARGIN_DEG, sensitivity_rows
from shiphandling.shipdata.seas import load_sea
from shiphandling.shipdata.ships import load_ship

E_SHIPS = ("E5-10", "E10-10", "E25-10", "E50-10")


def test_waves_raise_the_minimum_power_loss():
    """More wave yaw (larger RAO gain) can only cost more at the optimum: the minimum
    over the same (Kp, TD) grid rises with C_psi, and the optimum margin falls."""
    rows = sensitivity_rows([load_ship("E10-10")], [load_sea("standard")], [0.0, 0.1, 0.3], [None],
                            n=30)
    J = rows["J_min_percent"].to_numpy()
    assert J[0] < J[1] < J[2]
    assert rows["phase_margin_deg"].iloc[0] > rows["phase_margin_deg"].iloc[2]


def test_the_calibrated_sea_puts_every_optimum_margin_in_the_seeds_band():
    sea = load_sea("standard-120-seedmargin")
    assert sea.C_psi == 0.05
    rows = sensitivity_rows([load_ship(s) for s in E_SHIPS], [sea], [sea.C_psi], [None])
    lo, hi = SEED_MARGIN_DEG
    assert rows["phase_margin_deg"].between(lo, hi).all(), rows["phase_margin_deg"].tolist()
    assert (rows["J_min_percent"] < 0.5).all()          # ... but J stays far below 1 %
    # the default stand-in does not do it
    default = sensitivity_rows([load_ship(s) for s in E_SHIPS], [load_sea("standard-120")],
                               [0.3], [None])
    assert not default["phase_margin_deg"].between(lo, hi).all()


def test_sensitivity_cli_writes_tables_and_refuses_bad_values(tmp_path):
    r = run_cli("autopilot", "sensitivity", "--ships", "E10-10", "--sea", "standard",
                "--C-psi", "0.3", "--f", "table,1", "--n", "20", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "sensitivity_table.csv").exists() and "standard" in r.stdout
    bad = run_cli("autopilot", "sensitivity", "--f", "lots", "--out", str(tmp_path))
    assert bad.returncode == 2 and "--f must be" in bad.stderr and "Traceback" not in bad.stderr
