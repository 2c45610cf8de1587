"""Report workers are forked only from a process that runs no other thread (a thread
holding a lock at the fork leaves it held for ever in the child): measured, a forked
page worker hung in matplotlib while its parent ran pytest-xdist's reader thread and
tqdm's monitor thread, on a machine whose cores were busy, and the suite never ended."""
import subprocess
import sys

from helpers import ROOT, run_cli

PROBE = """
import threading
from shiphandling.experiments.analyze import can_fork_safely
from shiphandling.experiments.progress import Progress
alone = can_fork_safely()
bar = Progress(3, "pages")            # a bar must not start a thread of its own
bar.advance()
after_bar = threading.active_count()
stop = threading.Event()
t = threading.Thread(target=stop.wait)
t.start()
with_thread = can_fork_safely()
stop.set(); t.join(); bar.close()
print(alone, after_bar, with_thread)
"""


def test_workers_fork_only_from_a_process_with_one_thread():
    r = subprocess.run([sys.executable, "-c", PROBE], cwd=ROOT, capture_output=True,
                       text=True, timeout=120, env={"SHIPHANDLING_PROGRESS": "1",
                                                    "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["True", "1", "False"]


def test_a_command_in_its_own_process_still_forks_and_draws_every_page(tmp_path):
    """`analyze --report` in its own (one-thread) process draws with forked workers, as
    users run it; the suite's own processes (with xdist's thread) spawn them instead."""
    study = tmp_path / "s"
    r = run_cli("simulate", "--protocol", ROOT / "experiments" / "data" / "default_protocol.toml",
                "--participant", "P1", "--out", study)
    assert r.returncode == 0, r.stderr
    probe = ("import sys, shiphandling.experiments.analyze as a\n"
             "orig = a._draw\n"
             "def seen(*x):\n"
             "    print('fork', a.can_fork_safely(), file=sys.stderr)\n"
             "    return orig(*x)\n"
             "a._draw = seen\n"
             "from shiphandling.main import main\n"
             f"sys.exit(main(['analyze', {str(study)!r}, '--report', {str(tmp_path / 'r')!r}]))\n")
    r = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode in (0, 1), r.stderr
    assert "fork True" in r.stderr
    report = tmp_path / "r"
    pages = [p for p in report.glob("*/index.html") if not p.parent.name.startswith(".")]
    assert len(pages) == 5 and (report / "index.html").exists()
