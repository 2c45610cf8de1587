"""One TrialRun for every runner (issue 30 item 2, experiments/trial_run.py): claim ->
open -> step -> finish -> index, an outcome keyed by spec.key, and nothing left running
or locked whatever goes wrong."""
from __future__ import annotations

import pytest
from helpers import write_protocol

from shiphandling.experiments import kinds
from shiphandling.experiments.catalogue import Catalogue
from shiphandling.experiments.lifecycle import TrialLifecycle
from shiphandling.experiments.protocol import load_protocol
from shiphandling.experiments.trial_log import read_sidecar
from shiphandling.experiments.trial_run import TrialRun, failed_outcome, run_trial

TRIAL = ('[[block.trial]]\nname = "a"\nship = "A10-10"\nsea = "heavy"\nduration_s = 20.0\n'
         'run_in_s = 5.0\n')


@pytest.fixture
def spec(tmp_path):
    return load_protocol(write_protocol(tmp_path / "p.toml", TRIAL)).trials_for("P001")[0]


class Breaks:
    """A helmsman whose hand slips at the 50th step."""

    kind = "test"

    def __init__(self):
        self.n = 0

    def command(self, obs):
        self.n += 1
        if self.n == 50:
            raise RuntimeError("the wheel came off")
        return 0.0

    def reset(self, rng=None):
        self.n = 0


def test_a_trial_that_fails_while_stepping_is_ended_aborted_and_released(tmp_path, spec):
    study = tmp_path / "s"
    with pytest.raises(RuntimeError, match="the wheel came off"):
        run_trial(spec, study, helm=Breaks())
    folder = TrialLifecycle(study).folder(spec)
    meta = read_sidecar(folder)
    assert meta["status"] == "aborted" and "the wheel came off" in meta["error"]
    with Catalogue(study) as cat:
        assert cat.frame().set_index("key").loc[spec.key, "status"] == "aborted"
    again = run_trial(spec, study)                 # the lock was released: it runs again
    assert again["status"] == "complete" and again["moved_aside"]


def test_a_claim_not_opened_is_released_and_another_run_waits_for_a_held_one(tmp_path, spec):
    study = tmp_path / "s"
    first = TrialRun(TrialLifecycle(study), spec)
    assert first.claim() is None                   # claimed, to be run
    busy = TrialRun(TrialLifecycle(study), spec).claim()
    assert busy.status == "busy" and busy.key == spec.key and busy.skipped
    first.release()
    second = TrialRun(TrialLifecycle(study), spec)
    assert second.claim() is None
    with pytest.raises(ValueError, match="no such helm"), second:
        raise ValueError("no such helm")
    third = TrialRun(TrialLifecycle(study), spec)   # the context released the claim
    assert third.claim() is None
    third.release()


def test_the_outcomes_are_the_summaries_the_runners_printed(tmp_path, spec):
    study = tmp_path / "s"
    done = run_trial(spec, study)
    assert set(done) == {"key", "path", "status", "skipped", "moved_aside", "n_samples",
                         "warnings"}
    assert done["key"] == spec.key
    assert done["n_samples"] == read_sidecar(TrialLifecycle(study).folder(spec))["n_samples"] > 0
    skipped = run_trial(spec, study)
    assert skipped == {"key": spec.key, "path": done["path"], "status": "complete",
                       "skipped": True, "warnings": []}
    failed = failed_outcome(spec, OSError("disk full")).to_dict()
    assert failed == {"key": spec.key, "status": "failed", "error": "OSError: disk full"}
    with Catalogue(study) as cat:                  # a failed row joins the catalogue's
        assert failed["key"] in set(cat.frame()["key"])


def test_the_kinds_session_is_opened_only_by_the_run(tmp_path, spec, monkeypatch):
    """A log that cannot be opened leaves no claim behind."""
    study = tmp_path / "s"
    kind = kinds.kind_of(spec)

    def broken(*args, **kw):
        raise OSError("read-only disk")

    monkeypatch.setattr(type(kind), "session", broken)
    run = TrialRun(TrialLifecycle(study), spec)
    assert run.claim() is None
    with pytest.raises(OSError, match="read-only disk"):
        run.open()
    monkeypatch.undo()
    assert TrialRun(TrialLifecycle(study), spec).claim() is None
