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
