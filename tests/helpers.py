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

