"""The trial-kind registry: a toy kind (tests/toy_kind.py, a fixed-rudder free run)
registered from outside the packages runs through simulate -> replay --check ->
analyze -> trials list; nothing outside the registry compares kind names."""
import json
import os
import re

import pytest
from helpers import ROOT, write_protocol

FREE_RUN = ('[[block.trial]]\nname = "spiral-{d}"\nkind = "freerun"\nship = "{s}"\n'
            'rudder_deg = {d}\nduration_s = 600.0\n')


def cli(*args):
    import subprocess
    import sys

    env = dict(os.environ, SHIPHANDLING_KINDS="toy_kind",
               PYTHONPATH=str(ROOT / "tests") + os.pathsep + os.environ.get("PYTHONPATH", ""))
    return subprocess.run([sys.executable, "main.py", *map(str, args)], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=300)


def test_a_toy_kind_runs_through_every_command(tmp_path):
    trials = FREE_RUN.format(d=10.0, s="S10-0") + FREE_RUN.format(d=-5.0, s="A10-10")
    proto = write_protocol(tmp_path / "p.toml", trials)
    sim = cli("simulate", "--protocol", proto, "--participant", "P1", "--out", tmp_path / "s",
              "--json")
    assert sim.returncode == 0, sim.stderr
    paths = [r["path"] for r in json.loads(sim.stdout)]
    assert len(paths) == 2
    for p in paths:
        rep = cli("replay", p, "--check")
        assert rep.returncode == 0 and "check passed: free run" in rep.stdout, rep.stderr
    an = cli("analyze", tmp_path / "s", "--json", "--report", tmp_path / "r")
    assert an.returncode == 0, an.stderr
    rows = json.loads(an.stdout)
    for r in rows:   # the log's steady turn equals (AII.1)'s steady-turn root
        assert r["steady_rate_degps"] == pytest.approx(r["predicted_rate_degps"], rel=2e-3)
    assert "free runs (2)" in (tmp_path / "r" / "index.html").read_text()
    listed = cli("trials", "list", tmp_path / "s", "--json")
    assert listed.returncode == 0, listed.stderr
    got = {r["trial"]: r["steady_rate_degps"] for r in json.loads(listed.stdout)}
    assert set(got) == {"spiral-10.0", "spiral--5.0"} and all(v is not None for v in got.values())


def test_an_unknown_kind_is_refused_naming_the_known_ones(tmp_path):
    proto = write_protocol(tmp_path / "p.toml", FREE_RUN.format(d=10.0, s="S10-0"))
    p = cli("simulate", "--protocol", proto, "--out", tmp_path / "s")   # toy kind known here
    assert p.returncode == 0, p.stderr
    from helpers import run_cli

    q = run_cli("simulate", "--protocol", proto, "--out", tmp_path / "t")   # not registered
    assert q.returncode == 2 and "kind must be one of" in q.stderr and "freerun" in q.stderr
    assert "Traceback" not in q.stderr


def test_no_module_outside_the_registry_compares_kind_names():
    # == or != against a kind's name, or a kind guessed from a spec dict with a default
    pattern = re.compile(r'''[!=]=\s*["'](dp|course)["']|["'](dp|course)["']\s*[!=]=|'''
                         r'''get\(\s*["']kind["']\s*,\s*["'](dp|course)["']''')
    offenders = []
    for package in ("sim", "shipdata", "specs", "analysis", "experiments", "ui", "cli"):
        for f in (ROOT / package).rglob("*.py"):
            if f.parent.name == "kinds" and f.name == "__init__.py":
                continue
            for n, line in enumerate(f.read_text(encoding="utf-8").splitlines(), 1):
                if pattern.search(line):
                    offenders.append(f"{f.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not offenders, offenders
    assert (ROOT / "main.py").read_text().count('"dp"') == 0


# ------------------------------------------------------------ the kind contract (issue 30 item 4)
@pytest.fixture
def registry(monkeypatch):
    """The kind registry with the toy kind in it, as it was again after the test (a kind
    left registered would add its columns to every later test's catalogue)."""
    import sys

    from shiphandling.experiments.kinds import registry as reg

    monkeypatch.setattr(reg, "_REGISTRY", dict(reg._REGISTRY))
    monkeypatch.syspath_prepend(str(ROOT / "tests"))
    sys.modules.pop("toy_kind", None)
    import toy_kind                                # registers FreeRunKind, in the copy

    yield reg, toy_kind
    sys.modules.pop("toy_kind", None)


@pytest.mark.parametrize("name", ["course", "dp", "freerun"])
def test_every_kind_keeps_the_contract(registry, name, tmp_path):
    from shiphandling.experiments.kinds.conformance import check_kind

    reg, _ = registry
    assert check_kind(reg.get(name), tmp_path) == []


def test_a_kind_that_breaks_the_contract_is_told_what(registry, tmp_path):
    from shiphandling.experiments.kinds.conformance import check_kind

    reg, toy = registry

    class Drifts(toy.FreeRunKind):
        name = "drifts"
        example_trial = dict(toy.FreeRunKind.example_trial, colour="red")

        def replay(self, log, spec, out_dir=None):       # replays on another ship
            from dataclasses import replace

            return super().replay(log, replace(spec, ship=replace(spec.ship, K=spec.ship.K * 1.1)))

        def describe(self, d):
            return ""

    kind = reg.register(Drifts())
    problems = check_kind(kind, tmp_path / "a")
    assert any("outside protocol_keys: ['colour']" in p for p in problems)
    kind.example_trial = toy.FreeRunKind.example_trial
    problems = check_kind(kind, tmp_path / "b")
    assert any(p.startswith("replay does not reproduce its own log") for p in problems)
    assert "describe() gives no line" in problems
    assert "the protocol built a spec of kind 'freerun'" in problems   # its specs are the toy's


def test_a_kind_without_its_running_hooks_cannot_be_made(registry):
    """TrialKind is an abstract base class: a kind that forgets a hook fails at once,
    not when a volunteer's trial first needs it."""
    from shiphandling.experiments.kinds import TrialKind

    class Half(TrialKind):
        name = "half"

        def build_spec(self, ctx):
            return None

    with pytest.raises(TypeError, match="abstract method"):
        Half()


def _plain_toml(v) -> bool:
    if isinstance(v, dict):
        return all(isinstance(k, str) and _plain_toml(x) for k, x in v.items())
    if isinstance(v, list):
        return all(_plain_toml(x) for x in v)
    return isinstance(v, (str, int, float, bool))


@pytest.mark.parametrize("protocol", ["default_protocol.toml", "dp_protocol.toml"])
def test_checked_tables_hold_protocol_data_and_typed_objects_travel_apart(protocol):
    """The kinds put the loaded ship, sea, vessel, layout and weather into the checked
    table dict under ``_ship``, ``_sea``, ``_vessel``...; they travel as the typed
    ``CheckedTrial.resolved`` now, and the table holds what the protocol file says."""
    from shiphandling.experiments import kinds
    from shiphandling.experiments.protocol import load_protocol

    study = load_protocol(ROOT / "experiments" / "data" / protocol)
    checked = [t for b in study.blocks for t in b.trials]
    assert checked and all(isinstance(t, kinds.CheckedTrial) for t in checked)
    for t in checked:
        assert _plain_toml(t.table) and not any(k.startswith("_") for k in t.table), t.table
        assert t.resolved is not None and not isinstance(t.resolved, dict)
    spec = study.trials_for("P1")[0]
    first = next(t for b in study.blocks for t in b.trials if t.table["name"] == spec.trial)
    if spec.kind == "course":
        assert (spec.ship, spec.sea) == (first.resolved.ship, first.resolved.sea)
    else:
        assert (spec.vessel, spec.layout) == (first.resolved.vessel, first.resolved.layout)


OLD_CATALOGUE_COLUMNS = [
    "key", "study", "participant", "block", "sequence", "trial", "ship", "sea", "practice",
    "status", "path", "start_utc", "end_utc", "n_samples", "kind", "allocator", "scores_json",
    "updated_utc"]
"""The base schema's columns when ``allocator`` was written into it (before 2026-12)."""


def _columns(study):
    import sqlite3

    from shiphandling.experiments.catalogue import Catalogue

    with Catalogue(study):
        pass
    con = sqlite3.connect(study / "catalogue.sqlite")
    try:
        return [r[1] for r in con.execute("PRAGMA table_info(trials)")]
    finally:
        con.close()


def test_kind_specific_catalogue_columns_are_the_kinds(registry, tmp_path):
    """The catalogue wrote the DP-only ``allocator`` column itself; a kind's own columns
    are its ``catalogue_columns`` now: the catalogue names none, a new catalogue keeps the
    old order, and a kind that declares a column gets it (filled, or empty for the
    others)."""
    from shiphandling.experiments import catalogue

    reg, toy = registry
    assert "allocator" not in (ROOT / "experiments" / "catalogue.py").read_text()
    assert reg.get("dp").catalogue_columns == {"allocator": "TEXT"}
    cols = _columns(tmp_path / "a")
    assert cols[:len(OLD_CATALOGUE_COLUMNS)] == OLD_CATALOGUE_COLUMNS
    assert set(cols) - set(OLD_CATALOGUE_COLUMNS) == set(catalogue._wanted_columns()) - {
        "kind", "allocator"}

    class Berths(toy.FreeRunKind):
        name = "berths"
        catalogue_columns = {"berth": "TEXT"}

        def catalogue_fields(self, spec):
            return {**super().catalogue_fields(spec), "berth": "north quay"}

    reg.register(Berths())
    assert "berth" in _columns(tmp_path / "b")
    from shiphandling.experiments.protocol import load_protocol

    course = load_protocol(ROOT / "experiments" / "data" / "default_protocol.toml").trials_for("P1")[0]
    fields = reg.catalogue_fields(course)
    assert list(fields)[:3] == ["ship", "sea", "allocator"]        # the rows' old order
    assert fields["berth"] is None and fields["allocator"] is None and fields["ship"] == course.ship.name


def _course_line(**loop):
    from shiphandling.experiments.kinds.course.kind import CourseKind

    d = {"key": "p/01-main-A10-10", "ship": "A10-10", "theta_c_deg": -13.9,
         "rms_heading_deg": 1.0, "rms_rudder_deg": 4.0, "coherence_mean": 0.8,
         "crossover_rad_s": 0.1494, "phase_margin_deg": 30.005, "helmsman_lead_deg": 50.655,
         "crossover_ci_rad_s": None, "phase_margin_ci_deg": None, "helmsman_lead_ci_deg": None,
         **loop}
    return CourseKind().describe(d)


def test_a_trial_line_rounds_each_loop_measure_to_its_interval():
    """The terminal line prints a loop measure to the decimal its interval carries, as
    the trial and study pages do (analysis.report.rounding): a +-0.016 deg margin
    interval does not print as '[30.0, 30.0]', a +-8 deg one gives no false decimals,
    and a measure without an interval keeps one decimal."""
    narrow = _course_line(phase_margin_ci_deg=[29.989, 30.021])
    assert "phase margin 30.005 [29.989, 30.021] deg" in narrow, narrow
    wide = _course_line(phase_margin_ci_deg=[22.0, 38.0], helmsman_lead_ci_deg=[42.7, 58.6])
    assert "phase margin 30.0 [22.0, 38.0] deg" in wide and "lead 50.7 [42.7, 58.6]" in wide, wide
    bare = _course_line()
    assert "phase margin 30.0 deg" in bare and "crossover 0.149 rad/s" in bare, bare
    withheld = _course_line(crossover_rad_s=None, phase_margin_deg=None, helmsman_lead_deg=None)
    assert "crossover - rad/s, phase margin - deg" in withheld, withheld
