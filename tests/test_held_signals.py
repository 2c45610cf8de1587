"""Ctrl-C and SIGTERM while a group's logs are written (experiments.held_signals):
interrupted there, trials whose samples were all computed were left unfinished."""
import json
import signal
import subprocess
import sys

import pytest
from helpers import (ROOT, ctrl_c_as_in_a_terminal, run_cli, wait_for_cpu, wait_until,
                     write_protocol)

from shiphandling.experiments.held_signals import held_signals
from shiphandling.experiments.trial_log import SAMPLES, read_trial


@pytest.fixture(autouse=True)
def ctrl_c_raises():
    """Ctrl-C raising KeyboardInterrupt here, as in a terminal, even when the suite was
    started in the background (SIGINT inherited ignored)."""
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, before)


def test_a_ctrl_c_in_the_block_comes_after_it(capfd):
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with held_signals():
            signal.raise_signal(signal.SIGINT)
            reached.append("the rest of the block")
    assert reached == ["the rest of the block"]
    assert "writing the logs already computed" in capfd.readouterr().err
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_a_second_ctrl_c_stops_at_once():
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with held_signals():
            signal.raise_signal(signal.SIGINT)
            reached.append(1)
            signal.raise_signal(signal.SIGINT)
            reached.append(2)
    assert reached == [1]


def test_sigterm_reaches_its_own_handler_after_the_block():
    def terminate(signum, frame):
        raise SystemExit(128 + signum)

    before = signal.signal(signal.SIGTERM, terminate)
    try:
        reached = []
        with pytest.raises(SystemExit) as exc:
            with held_signals():
                signal.raise_signal(signal.SIGTERM)
                reached.append("written")
        assert reached == ["written"] and exc.value.code == 128 + signal.SIGTERM
        assert signal.getsignal(signal.SIGTERM) is terminate
    finally:
        signal.signal(signal.SIGTERM, before)


def test_nothing_is_held_without_a_signal():
    with held_signals():
        pass
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


TRIAL = '[[block.trial]]\nname = "a"\nship = "A10-10"\nsea = "heavy"\nduration_s = 600.0\nrun_in_s = 60.0\n'


def test_ctrl_c_while_a_group_is_written_keeps_the_whole_group(tmp_path):
    """A real batch of two groups of 40, interrupted as the first group's logs are
    written: all 40 are complete (before: those not yet written were left incomplete),
    the second group never starts, exit 130."""
    proto = write_protocol(tmp_path / "p.toml", TRIAL)
    study = tmp_path / "s"
    p = subprocess.Popen([sys.executable, "main.py", "batch", "--protocol", str(proto),
                          "--participants", "80", "--group-size", "40", "--out", str(study),
                          "--quiet"], cwd=ROOT, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True,
                         preexec_fn=ctrl_c_as_in_a_terminal)
    wait_until(lambda: list(study.glob(f"*/*/{SAMPLES}")), 600,
               "the first log of the group to be written", poll_s=0.002)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(60)
    assert p.returncode == 130 and "Traceback" not in err, err
    listed = json.loads(run_cli("trials", "list", study, "--json").stdout)
    assert [d["status"] for d in listed] == ["complete"] * 40
    assert "writing the logs already computed" in err


@pytest.mark.parametrize("argv, line", [
    (["simulate", "--ship", "A10-10", "--sea", "heavy", "--out", "s"],
     "a trial in progress was kept as aborted"),
    (["batch", "--protocol", "p.toml", "--participants", "2", "--out", "s"],
     "a trial in progress was kept as aborted"),
    (["batch", "--protocol", "p.toml", "--participants", "2", "--out", "s", "--scores-only"],
     "no scores written (an earlier scores.csv is unchanged)"),
    (["analyze", "s"], None), (["trials", "list", "s"], None)])
def test_the_interrupt_line_says_what_the_command_leaves(argv, line):
    """Every command used to say a trial in progress was kept as aborted, also those
    that run none (analyze, scores only)."""
    from shiphandling.main import build_parser, interrupted_line

    said = interrupted_line(build_parser().parse_args(argv))
    assert said.startswith("interrupted: stopped")
    assert (line in said) if line else said == "interrupted: stopped"


def test_ctrl_c_of_a_scores_only_batch_keeps_the_earlier_table(tmp_path):
    proto = write_protocol(tmp_path / "p.toml", TRIAL)
    out = tmp_path / "s"
    assert run_cli("batch", "--protocol", proto, "--participants", "3", "--out", out,
                   "--scores-only", "--quiet").returncode == 0
    before = (out / "scores.csv").read_bytes()
    p = subprocess.Popen([sys.executable, "main.py", "batch", "--protocol", str(proto),
                          "--participants", "5000", "--out", str(out), "--scores-only",
                          "--quiet"], cwd=ROOT, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True,
                         preexec_fn=ctrl_c_as_in_a_terminal)
    wait_for_cpu(p.pid, 2.5)          # past start-up, scoring (not a wall-clock guess)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(120)
    assert p.returncode == 130, err
    assert err.strip() == "interrupted: stopped; no scores written (an earlier scores.csv is unchanged)"
    assert (out / "scores.csv").read_bytes() == before
    assert not list(out.glob("scores.previous-*"))


@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGHUP, 129)],
                         ids=["SIGTERM", "SIGHUP"])
def test_sigterm_and_sighup_end_a_trial_as_ctrl_c_does(tmp_path, signum, code):
    """Issue 31 item 6: the process died (rc -15 / -1) with no message and the trial
    stayed incomplete; now it is aborted, one line says so, exit 128 + the signal."""
    study = tmp_path / "s"
    p = subprocess.Popen([sys.executable, "main.py", "simulate", "--ship", "A10-10", "--sea",
                          "heavy", "--duration", "20000", "--out", str(study)], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    def stepping():
        part = list(study.rglob(f"{SAMPLES}.part"))
        return part and part[0].stat().st_size > 20000
    wait_until(stepping, 300, "the trial to log its first samples")
    p.send_signal(signum)
    out, err = p.communicate(120)
    assert p.returncode == code, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    name = signal.Signals(signum).name
    assert err.startswith(f"terminated ({name}): stopped; a trial in progress was kept as aborted")
    (log,) = [read_trial(f.parent) for f in study.rglob("trial.json")]
    assert log.status == "aborted" and len(log.frame) > 0 and not log.problems
    listed = json.loads(run_cli("trials", "list", study, "--json").stdout)
    assert [d["status"] for d in listed] == ["aborted"]


def test_sigterm_of_a_batch_with_workers_stops_them_and_aborts_their_trials(tmp_path):
    psutil = pytest.importorskip("psutil")
    proto = write_protocol(tmp_path / "p.toml", TRIAL.replace("600.0", "20000.0"))
    study = tmp_path / "s"
    p = subprocess.Popen([sys.executable, "main.py", "batch", "--protocol", str(proto),
                          "--participants", "4", "--workers", "2", "--group-size", "1",
                          "--out", str(study), "--quiet"], cwd=ROOT,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_until(lambda: len(list(study.rglob(f"{SAMPLES}.part"))) >= 2, 300,
               "two trials to open on the workers")
    workers = psutil.Process(p.pid).children(recursive=True)
    p.send_signal(signal.SIGTERM)
    out, err = p.communicate(120)
    assert p.returncode == 143, err
    assert "Traceback" not in err and "terminated (SIGTERM)" in err
    gone, alive = psutil.wait_procs(workers, timeout=60)
    assert not alive
    logs = {str(f.parent.relative_to(study)): read_trial(f.parent)
            for f in study.rglob("trial.json")}
    statuses = {k: (v.status, v.meta.get("error"), len(v.frame)) for k, v in logs.items()}
    assert statuses and {s for s, _, _ in statuses.values()} <= {"aborted", "complete"}, statuses
    assert "aborted" in {s for s, _, _ in statuses.values()}


_SECOND_SIGTERM_WHILE_FINALISING = """
import os, signal, sys
from shiphandling.experiments import workers
from shiphandling.experiments.trial_run import run_trial
from shiphandling.experiments.trial_log import TrialLogWriter
from shiphandling.shipdata.seas import load_sea
from shiphandling.shipdata.ships import load_ship
from shiphandling.specs.course import TrialSpec
from shiphandling.specs.operators import operator_from_table

workers.init_worker()
close = TrialLogWriter.close

def close_while_terminated_again(self, *a, **kw):
    os.kill(os.getpid(), signal.SIGTERM)     # as the pool's manager thread does
    return close(self, *a, **kw)

TrialLogWriter.close = close_while_terminated_again
spec = TrialSpec(study="s", participant="P1", block="b", sequence=1, trial="t",
                 ship=load_ship("A10-10"), sea=load_sea("heavy"), duration_s=20000.0,
                 run_in_s=0.0, seed=1, disturbance="random",
                 operator=operator_from_table({"kind": "mcruer"}))

class Helm:
    kind = "test"
    n = 0
    def reset(self, rng=None): pass
    def command(self, obs):
        self.n += 1
        if self.n == 200:
            os.kill(os.getpid(), signal.SIGTERM)      # the parent's stop_workers
        return 0.0

workers.worker_task(run_trial, spec, sys.argv[1], Helm())
"""


def test_a_second_sigterm_while_a_worker_finalises_its_trial_leaves_it_aborted(tmp_path):
    """Seen in a fresh-clone run under load: a batch SIGTERMed with two workers left one
    trial ``incomplete``. One worker exits after aborting its trial; the pool's manager
    thread then SIGTERMs every other worker, and that second signal cut the first
    worker's finalising. A worker now ends its trial on the first SIGTERM and ignores
    the rest."""
    script = tmp_path / "w.py"
    script.write_text(_SECOND_SIGTERM_WHILE_FINALISING)
    p = subprocess.run([sys.executable, str(script), str(tmp_path / "s")], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 143, p.stderr
    (log,) = [read_trial(f.parent) for f in (tmp_path / "s").rglob("trial.json")]
    assert log.status == "aborted" and log.meta["error"] == "SystemExit: 143", log.meta
    assert len(log.frame) >= 199 and not log.problems
