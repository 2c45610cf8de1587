"""Small helpers shared by tests (not fixtures)."""
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_cli(*args, timeout=300):
    """Run ``main.py`` as a user would; returns the CompletedProcess."""
    return subprocess.run([sys.executable, "main.py", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def write_protocol(path: Path, trials: str, extra: str = "") -> Path:
    """A small protocol file with the given [[block.trial]] text."""
    path.write_text(f'[study]\nname = "t"\norder_seed = 1\n{extra}\n'
                    f'[[block]]\nname = "main"\n{trials}\n')
    return path


def ctrl_c_as_in_a_terminal() -> None:
    """``preexec_fn`` for a child sent Ctrl-C: SIGINT back to its default, as for a
    terminal's foreground job (a suite started in the background, ``make test &``,
    passes SIGINT on ignored, and Python then never raises KeyboardInterrupt)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)



def wait_until(predicate, timeout_s: float, what: str, poll_s: float = 0.05):
    """Poll ``predicate`` until it is true (returning its value) or fail naming ``what``
    after ``timeout_s``. Deadlines are generous: a suite on a busy machine runs several
    times slower than on an idle one, and a wait must never assume an idle machine."""
    import time

    import pytest

    deadline = time.monotonic() + timeout_s
    while True:
        value = predicate()
        if value:
            return value
        if time.monotonic() > deadline:
            pytest.fail(f"waited {timeout_s:g} s for {what}")
        time.sleep(poll_s)


def wait_for_cpu(pid: int, cpu_s: float, timeout_s: float = 300.0) -> None:
    """Wait until process ``pid`` has used ``cpu_s`` seconds of CPU: a point in its run
    that does not move when the machine is busy, unlike a wall-clock sleep."""
    import psutil

    def used():
        t = psutil.Process(pid).cpu_times()
        return t.user + t.system >= cpu_s

    wait_until(used, timeout_s, f"process {pid} to use {cpu_s:g} s of CPU")
