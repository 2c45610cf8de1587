"""``main.py ships`` as a user runs it."""
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(*args):
    return subprocess.run([sys.executable, "main.py", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


def test_ships_json_fields_and_values():
    p = run("ships", "--json")
    assert p.returncode == 0, p.stderr
    rows = json.loads(p.stdout)
    fields = {"name", "K", "T1", "T2", "T3", "alpha", "TE", "L", "V", "loop_width_deg",
              "theta_c_deg", "omega_theta_c"}
    assert all(fields <= set(r) for r in rows)
    e = {r["name"]: r for r in rows}["E10-10"]
    assert abs(e["loop_width_deg"] - 10) < 0.2 and e["K"] == -0.13


def test_ships_table_and_help():
    p = run("ships", "A10-10")
    assert p.returncode == 0 and "A10-10" in p.stdout and "-13.8" in p.stdout
    assert run("--help").returncode == 0
    h = run("ships", "--help")
    assert h.returncode == 0 and "theta_c" in h.stdout


def test_unknown_ship_is_a_clean_error():
    p = run("ships", "E10-99")
    assert p.returncode == 2
    assert "E10-99" in p.stderr and "E10-10" in p.stderr
    assert "Traceback" not in p.stderr


def test_bad_ship_file_names_the_field(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('[[ship]]\nname = "bad"\nK = -0.1\nT1 = -20.0\nT2 = 0.0\nT3 = 5.0\n'
                 'alpha = 0.0\nTE = 2.5\nrate_max_degps = 3.0\n')
    p = run("ships", str(f))
    assert p.returncode == 2 and "'T2'" in p.stderr and "Traceback" not in p.stderr
    f.write_text('[[ship]]\nname = "bad"\nK = -0.1\nT1 = -20.0\nT2 = 3.0\nT3 = 5.0\n'
                 'alpha = 0.0\nTE = -1\nrate_max_degps = 3.0\n')
    p = run("ships", str(f))
    assert p.returncode == 2 and "'TE'" in p.stderr
    f.write_text('[[ship]]\nname = "bad"\nK = nan\nT1 = -20.0\nT2 = 3.0\nT3 = 5.0\n'
                 'alpha = 0.0\nTE = 1\nrate_max_degps = 3.0\n')
    p = run("ships", str(f))
    assert p.returncode == 2 and "'K'" in p.stderr and "finite" in p.stderr
