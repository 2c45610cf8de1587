"""Small helpers shared by tests (not fixtures)."""
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_cli(*args, timeout=300, process=False):
    """Run the command line ``main.py ARGS`` and return a CompletedProcess (args,
    returncode, stdout, stderr), as a user's shell would see it.

    By default the command runs in this test process (:func:`run_cli_here`): a fresh
    interpreter costs 1-2 s of imports, and the suite runs about 200 commands. A test
    that needs a process of its own (signals, kill -9, another process's environment,
    a timeout) passes ``process=True``; ``SHIPHANDLING_TEST_CLI=process`` runs every
    command in its own interpreter, as the suite did before (README, Testing)."""
    if process or os.environ.get("SHIPHANDLING_TEST_CLI") == "process":
        return subprocess.run([sys.executable, "main.py", *map(str, args)], cwd=ROOT,
                              capture_output=True, text=True, timeout=timeout)
    return run_cli_here(*args)


def run_cli_here(*args) -> subprocess.CompletedProcess:
    """``main.main(ARGS)`` in this process, from the checkout as ``python main.py`` runs
    it: standard output and error captured as text, the exit code of ``sys.exit(main())``
    (an argparse error's 2, an uncaught exception's traceback on stderr and 1), and the
    working folder, the environment and the signal handlers as they were before (a
    command may set, e.g., the figure format for the workers it starts)."""
    import contextlib
    import io
    import signal
    import traceback

    from shiphandling import main as entry

    argv = [str(a) for a in args]
    out, err = io.StringIO(), io.StringIO()
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)}
    cwd, environ = os.getcwd(), dict(os.environ)
    os.chdir(ROOT)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                code = entry.main(argv)
            except SystemExit as exc:
                code = exc.code
            except Exception:                    # as the interpreter reports it
                traceback.print_exc()
                code = 1
    finally:
        os.chdir(cwd)
        os.environ.clear()
        os.environ.update(environ)
        for s, h in handlers.items():
            signal.signal(s, h)
        _close_figures()
    if code is None:
        code = 0
    elif not isinstance(code, int):              # sys.exit("message")
        err.write(f"{code}\n")
        code = 1
    return subprocess.CompletedProcess(["main.py", *argv], code, out.getvalue(), err.getvalue())


def _close_figures() -> None:
    """Figures a command left open would pile up over the suite's commands."""
    plt = sys.modules.get("matplotlib.pyplot")
    if plt is not None:
        plt.close("all")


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
