"""Logs from outside this simulator (issue 32 item 6): `trials import` files a foreign CSV
as a trial with the helmsman of operator kind ``external``; it is then listed, analysed,
exported and replayed like any other, and nothing can run a trial with that kind."""
import json

import pandas as pd
import pytest
from helpers import run_cli, write_protocol
from synthetic_operators import simulate_many

from shiphandling.experiments.trial_log import read_trial


@pytest.fixture(scope="module")
def trial():
    """A PID-form helmsman's 10-minute trial (the samples a foreign simulator sends)."""
    return simulate_many("pid", "A10-10", 600.0, [3], 1.25, "heavy")[0]


def _foreign_csv(path, frame, decimals=6, **changes):
    """The trial as another lab writes it: its own column order, six decimals, an extra
    column, the ordered course given; ``changes`` replace columns."""
    cols = {"disturbance_degps": frame.disturbance_degps, "t_s": frame.t_s,
            "rudder_deg": frame.rudder_deg, "lab_note": "x", "helm_cmd_deg": frame.helm_cmd_deg,
            "heading_deg": frame.heading_deg, "course_deg": frame.course_deg}
    cols.update(changes)
    pd.DataFrame(cols).round(decimals).to_csv(path, index=False)
    return path


def _import(csv, study, *more):
    return run_cli("trials", "import", csv, "--out", study, "--ship", "A10-10", "--sea", "heavy",
                   "--participant", "L7", "--trial", "t1", "--source", "lab X", *more)


def test_an_imported_log_is_analysed_listed_exported_and_replayed(tmp_path, trial):
    csv = _foreign_csv(tmp_path / "foreign.csv", trial["frame"])
    study = tmp_path / "s"
    p = _import(csv, study)
    assert p.returncode == 0, p.stderr
    assert "L7/01-imported-t1: imported, 12000 samples every 0.05 s" in p.stdout
    (folder,) = [f.parent for f in study.rglob("trial.json")]
    log = read_trial(folder)
    assert log.status == "complete" and not log.problems and not log.unbound
    assert log.meta["spec"]["operator"] == {"kind": "external", "source": "lab X"}
    assert len(log.meta["imported_from"]["sha256"]) == 64
    # the analysis of the imported log is that of the samples (to their six decimals)
    d = json.loads(run_cli("analyze", study, "--json").stdout)
    d = d[0] if isinstance(d, list) else d
    ref = trial["analysis"].to_dict(arrays=False)
    assert d["crossover_rad_s"] == pytest.approx(ref["crossover_rad_s"], rel=1e-4)
    assert d["phase_margin_deg"] == pytest.approx(ref["phase_margin_deg"], abs=0.01)
    assert d["rms_heading_deg"] == pytest.approx(ref["rms_heading_deg"], rel=1e-6)
    assert d["flags"] == ref["flags"]
    listed = json.loads(run_cli("trials", "list", study, "--json").stdout)
    assert [(r["key"], r["status"]) for r in listed] == [(log.meta["key"], "complete")]
    e = run_cli("export", study, "--out", tmp_path / "x")
    assert e.returncode == 0, e.stderr
    table = pd.read_csv(tmp_path / "x" / "trials.csv")
    assert table["phase_margin_deg"].iloc[0] == pytest.approx(d["phase_margin_deg"])
    # replay re-runs its helm through this simulator's ship; --check cannot apply
    r = run_cli("replay", folder)
    assert r.returncode == 0 and "replayed 12000 samples" in r.stdout, r.stderr
    c = run_cli("replay", folder, "--check")
    assert c.returncode == 2 and "imported from outside this simulator (lab X)" in c.stderr
    assert "Traceback" not in c.stderr
    again = _import(csv, study)
    assert again.returncode == 0 and "already imported" in again.stdout


@pytest.mark.parametrize("change, message", [
    ({"heading_deg": None}, "missing column(s) ['heading_deg']"),
    ({"rudder_deg": "bad"}, "line 2: rudder_deg is 'bad', not a finite number"),
    ("uneven", "line 103: t_s steps by"),
    ("short", "50 samples; a trial needs at least 100"),
    ("late", "t_s starts at"),
], ids=["missing", "not-a-number", "uneven-step", "short", "late-start"])
def test_a_bad_foreign_csv_is_refused_naming_what_is_wrong(tmp_path, trial, change, message):
    f = trial["frame"]
    if change == "uneven":
        t = f.t_s.to_numpy().copy()
        t[101:] += 0.01
        csv = _foreign_csv(tmp_path / "f.csv", f, t_s=t)
    elif change == "short":
        csv = _foreign_csv(tmp_path / "f.csv", f.iloc[:50])
    elif change == "late":
        csv = _foreign_csv(tmp_path / "f.csv", f, t_s=f.t_s + 1.0)
    else:
        cols = dict(change)
        if cols.get("heading_deg", 0) is None:
            csv = tmp_path / "f.csv"
            _foreign_csv(csv, f)
            pd.read_csv(csv).drop(columns="heading_deg").to_csv(csv, index=False)
        else:
            vals = f.rudder_deg.astype(object).copy()
            vals.iloc[0] = "bad"
            csv = _foreign_csv(tmp_path / "f.csv", f, decimals=6, rudder_deg=vals)
    p = _import(csv, tmp_path / "s")
    assert p.returncode == 2 and message in p.stderr, p.stderr
    assert "Traceback" not in p.stderr
    assert not list((tmp_path / "s").rglob("trial.json"))         # nothing half-written


def test_no_trial_can_be_run_with_an_external_helmsman(tmp_path):
    proto = write_protocol(tmp_path / "p.toml", '[[block.trial]]\nname = "a"\nship = "A10-10"\n'
                           'sea = "heavy"\nduration_s = 60.0\nrun_in_s = 6.0\n',
                           '[virtual]\nkind = "external"\nsource = "lab X"\n')
    p = run_cli("simulate", "--protocol", proto, "--out", tmp_path / "s")
    assert p.returncode == 2 and "kind 'external' steered outside this simulator" in p.stderr
    assert "Traceback" not in p.stderr
    assert not [f for f in (tmp_path / "s").rglob("trial.json")
                if read_trial(f.parent).status == "complete"]
    bad = run_cli("simulate", "--ship", "A10-10", "--sea", "heavy", "--operator", "external",
                  "--out", tmp_path / "s2")
    assert bad.returncode == 2 and "invalid choice: 'external'" in bad.stderr
