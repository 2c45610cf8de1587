"""Protocol files: validation messages naming file and key, and participant ordering."""
from collections import Counter

import pytest
from helpers import run_cli, write_protocol

from shiphandling.experiments.protocol import DEFAULT_PROTOCOL, ProtocolError, load_protocol, williams_row

TRIAL = '[[block.trial]]\nname = "{n}"\nship = "{s}"\nduration_s = 60.0\nrun_in_s = 10.0\n'


def three_trials():
    return "".join(TRIAL.format(n=n, s=s) for n, s in
                   [("a", "A10-4"), ("b", "A10-10"), ("c", "A10-20"), ("d", "E10-10")])


def test_default_protocol_loads():
    study = load_protocol(DEFAULT_PROTOCOL())
    specs = study.trials_for("P001")
    assert [s.practice for s in specs] == [True, False, False, False, False]
    assert {s.ship.name for s in specs[1:]} == {"A10-4", "A10-10", "E10-10", "E10-20"}
    assert all(s.sea.name == "heavy" and s.run_in_s < s.duration_s for s in specs)


@pytest.mark.parametrize("trial,needle", [
    ('[[block.trial]]\nname = "x"\nshipp = "A10-4"\n', "unknown key(s) ['shipp']"),
    ('[[block.trial]]\nname = "x"\n', "missing key 'ship'"),
    ('[[block.trial]]\nname = "x"\nship = "Z9"\n', "unknown ship 'Z9'"),
    ('[[block.trial]]\nname = "x"\nship = "A10-4"\nduration_s = -5.0\n', "duration_s must be > 0"),
    ('[[block.trial]]\nname = "x"\nship = "A10-4"\nduration_s = 30.0\nrun_in_s = 40.0\n', "run_in_s"),
    ('[[block.trial]]\nname = "x"\nship = "A10-4"\nsea = "typhoon"\n', "unknown sea state"),
    ('[[block.trial]]\nname = "x"\nship = "A10-4"\ndisturbance = "noise"\n', "disturbance must be"),
    ('[[block.trial]]\nname = "x"\nship = "A10-4"\ncourse_deg = [[5, 10]]\n', "start at t = 0"),
])
def test_validation_names_file_and_key(tmp_path, trial, needle):
    f = write_protocol(tmp_path / "p.toml", trial)
    with pytest.raises(ProtocolError) as exc:
        load_protocol(f)
    assert needle in str(exc.value) and "p.toml" in str(exc.value) and "trial[1]" in str(exc.value)


def test_unknown_virtual_operator(tmp_path):
    f = write_protocol(tmp_path / "p.toml", TRIAL.format(n="a", s="A10-4"),
                       extra='[virtual]\nkind = "robot"\n')
    with pytest.raises(ProtocolError, match="kind must be one of"):
        load_protocol(f)


def test_bad_protocol_cli_writes_nothing(tmp_path):
    f = write_protocol(tmp_path / "p.toml", '[[block.trial]]\nname = "x"\nship = "A10-4"\n'
                       'duration_s = -1.0\n')
    out = tmp_path / "out"
    p = run_cli("simulate", "--protocol", f, "--out", out)
    assert p.returncode == 2 and "duration_s" in p.stderr and "Traceback" not in p.stderr
    assert not out.exists()


def test_random_order_is_reproducible_and_differs_by_participant(tmp_path):
    f = write_protocol(tmp_path / "p.toml", three_trials())
    text = f.read_text().replace('name = "main"\n', 'name = "main"\norder = "random"\n')
    f.write_text(text)
    study = load_protocol(f)
    orders = {p: [s.trial for s in study.trials_for(p)] for p in ["P001", "P002", "P003", "P004"]}
    assert orders["P001"] == [s.trial for s in load_protocol(f).trials_for("P001")]
    assert len({tuple(o) for o in orders.values()}) > 1
    assert all(sorted(o) == ["a", "b", "c", "d"] for o in orders.values())


def test_latin_square_is_balanced():
    n = 4
    rows = [williams_row(n, r) for r in range(n)]
    assert all(sorted(r) == list(range(n)) for r in rows)
    assert all(sorted(col) == list(range(n)) for col in zip(*rows))      # Latin
    pairs = Counter((r[i], r[i + 1]) for r in rows for i in range(n - 1))
    assert set(pairs.values()) == {1} and len(pairs) == n * (n - 1)      # carry-over balanced


def test_same_trial_same_disturbance_seed_for_every_participant(tmp_path):
    f = write_protocol(tmp_path / "p.toml", three_trials())
    study = load_protocol(f)
    a = {s.trial: s.seed for s in study.trials_for("P001")}
    b = {s.trial: s.seed for s in study.trials_for("P007")}
    assert a == b and len(set(a.values())) == 4
