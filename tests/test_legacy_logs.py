"""Logs written before the trial-kind refactor (tests/fixtures/legacy_v1, sidecar format
1, written by commit 91b97d7 on another machine) still replay within the replay
tolerance (bit-exact only where the CPU kernel and library versions match those that
wrote them; they record none), rebuild their disturbance from the sidecar bit for bit,
read into typed specs and analyse."""
import json
import shutil

import numpy as np
import pytest
from helpers import ROOT, run_cli

from shiphandling.experiments import kinds
from shiphandling.experiments.trial_log import read_trial
from shiphandling.specs.course import trial_disturbance

FIXTURES = ROOT / "tests" / "fixtures" / "legacy_v1"
TRIALS = sorted(p.parent for p in FIXTURES.rglob("trial.json"))


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("legacy") / "study"
    shutil.copytree(FIXTURES, out)
    return out


def test_the_fixtures_are_format_1():
    assert len(TRIALS) == 4
    for t in TRIALS:
        meta = json.loads((t / "trial.json").read_text())
        assert meta["format_version"] == 1 and "dt" in meta


@pytest.mark.parametrize("trial", [t.relative_to(FIXTURES) for t in TRIALS], ids=str)
def test_legacy_logs_replay_within_tolerance_and_say_which(study, trial):
    """Exactness across machines is not promised (issue 29: the DP fixture replays with
    2.06e-13 on an EPYC with OPENBLAS_CORETYPE=Haswell): the check passes within the
    tolerance, and says whether it was exact and that the log records no environment."""
    r = run_cli("replay", study / trial, "--check", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    diff = max(d.get(k, 0.0) for k in ("max_abs_diff_deg", "max_position_diff_m",
                                       "max_heading_diff_deg", "max_azimuth_diff_deg"))
    e = d["exactness"]
    assert diff <= e["tolerance"] == 1e-9
    assert e["max_difference"] == diff
    assert e["verdict"] == ("exact" if diff == 0.0 else "within_tolerance")
    assert e["environment_differences"] == [
        "the log records no environment (written before sidecar format 3)"]
    text = run_cli("replay", study / trial, "--check")
    assert text.returncode == 0 and "check passed" in text.stdout
    assert ("replay exact: bit for bit" in text.stdout if diff == 0.0 else
            "the log records no environment" in text.stdout)


def test_a_legacy_sidecar_rebuilds_the_disturbance_it_logged():
    """Format 1 applied Table 4.2 to E-series ships by name; the typed spec read from
    the old sidecar must carry the same coefficient, so the series is the logged one.
    Bit for bit only with the numpy and CPU that wrote the logs (they record no
    environment): numpy 2.4.6 here gives sines that differ by up to 3.4e-16 rad/s, while
    the format-1 series without its Table 4.2 coefficient differs by 2.4e-5 rad/s."""
    for name in ("01-main-random-E10-10", "02-main-multisine-A10-10"):
        log = read_trial(FIXTURES / "P001" / name)
        spec = kinds.spec_from_meta(log.meta)
        series, _ = trial_disturbance(spec)
        np.testing.assert_allclose(series, log.frame["disturbance_radps"].to_numpy(),
                                   rtol=0, atol=1e-12)
    e10 = kinds.spec_from_meta(read_trial(FIXTURES / "P001" / "01-main-random-E10-10").meta)
    assert e10.ship.wind_f_deg_at(e10.sea.gamma_T) == 0.399      # Table 4.2, E10 at -150 deg


def test_legacy_logs_analyse_with_scores_from_their_samples(study):
    r = run_cli("analyze", study, "--json")
    assert r.returncode == 0, r.stderr
    rows = {"/".join(d["key"].split("/")[-2:]): d for d in json.loads(r.stdout)}
    assert len(rows) == 4
    for t in TRIALS:
        log = read_trial(t)
        key = str(t.relative_to(FIXTURES))
        spec = kinds.spec_from_meta(log.meta)
        part = log.frame[log.frame.t_s >= spec.run_in_s - 1e-9]
        if spec.kind == "dp":
            want = np.sqrt(np.mean(part.position_offset_m.to_numpy() ** 2))
            assert rows[key]["rms_position_m"] == pytest.approx(want, rel=1e-12)
        else:
            want = np.sqrt(np.mean(part.heading_error_deg.to_numpy() ** 2))
            assert rows[key]["rms_heading_deg"] == pytest.approx(want, rel=1e-12)
    human = rows["H001/01-human-keyboard-A10-10"]
    assert human["status"] == "aborted"
