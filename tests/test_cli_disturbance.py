"""``main.py disturbance`` as a user runs it."""
import json

from helpers import run_cli as run


def test_disturbance_json_and_plot(tmp_path):
    png = tmp_path / "d.png"
    p = run("disturbance", "--sea", "heavy", "--ship", "A10-10", "--json", "--plot", str(png))
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert abs(d["rms_degps"] / d["target_rms_degps"] - 1) < 0.05
    assert 0 < d["peak_wind_radps"] < d["peak_wave_radps"] < 2
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"


def test_disturbance_bad_inputs_are_clean():
    for args, needle in [(["--sea", "typhoon", "--ship", "E10-10"], "typhoon"),
                         (["--sea", "standard", "--ship", "X1"], "X1"),
                         (["--sea", "standard", "--ship", "E10-10", "--duration", "-5"], "duration")]:
        p = run("disturbance", *args)
        assert p.returncode == 2 and needle in p.stderr and "Traceback" not in p.stderr
