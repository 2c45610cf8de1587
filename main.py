"""Ship handling simulator - command line.

Thin layer: parses arguments, calls ``experiments`` / ``analysis``, prints.
Exit codes: 0 ok, 1 a check failed (or a trial was skipped), 2 bad input,
130 interrupted (Ctrl-C; a trial in progress is kept as aborted, see interrupted_line),
143 and 129 for SIGTERM and SIGHUP, which end a command the same way.
User errors never print a traceback; bugs always do (cli.user_errors tells them apart).
"""

from __future__ import annotations

import argparse
import sys

if __name__ == "__main__" and __package__ in (None, ""):
    # `python main.py` from a checkout: make sure the checkout is the package
    # `shiphandling` (an editable install already maps it; a bare checkout is mapped here)
    import importlib.util as _util
    from pathlib import Path as _Path

    if _util.find_spec("shiphandling") is None:
        _root = _Path(__file__).resolve().parent
        _spec = _util.spec_from_file_location("shiphandling", _root / "__init__.py",
                                              submodule_search_locations=[str(_root)])
        _package = _util.module_from_spec(_spec)
        sys.modules["shiphandling"] = _package
        _spec.loader.exec_module(_package)

from shiphandling.cli import (
    allocation,
    analysis_cmds,
    autopilot,
    export,
    maneuver,
    monitor,
    ships,
    study,
    trials,
)
from shiphandling.cli.common import CheckFailed
from shiphandling.cli.user_errors import is_user_error
from shiphandling.experiments.held_signals import Terminated, terminate_as_interrupt

__all__ = ["main", "build_parser"]

OPTIONAL_LIBRARIES = {"pygame": "station", "dask": "cluster", "distributed": "cluster"}
"""Libraries of the install extras (pyproject.toml), by the extra that brings them."""


def version() -> str:
    """The installed package's version (package metadata), or a note when not installed."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as dist_version

    try:
        return dist_version("shiphandling")
    except PackageNotFoundError:
        return "(not installed: run `make test` or `pip install .`)"


def build_parser() -> argparse.ArgumentParser:
    prog = "shiphandling" if sys.argv and sys.argv[0].endswith("shiphandling") else "main.py"
    p = argparse.ArgumentParser(
        prog=prog,
        description="Human-in-the-loop ship handling simulator after Hasegawa (1982): "
        "steering trials, headless replay and analysis.",
    )
    p.add_argument("--version", action="version", version=f"shiphandling {version()}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in (ships, trials, analysis_cmds, autopilot, allocation, maneuver, study, monitor,
                   export):
        module.register(sub)
    return p


def interrupted_line(args) -> str:
    """The one line Ctrl-C prints: what the stopped command leaves behind."""
    if getattr(args, "scores_only", False):
        return "interrupted: stopped; no scores written (an earlier scores.csv is unchanged)"
    if getattr(args, "runs_trials", False):
        return "interrupted: stopped; a trial in progress was kept as aborted (resume reruns it)"
    return "interrupted: stopped"


def main(argv: list[str] | None = None) -> int:
    import warnings

    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        with terminate_as_interrupt(), warnings.catch_warnings():
            # numpy's RuntimeWarnings (a mean of nothing, a division by zero in a flagged
            # estimate) are not messages for a researcher: the results say what is missing
            warnings.simplefilter("ignore", RuntimeWarning)
            return args.func(args)
    except CheckFailed as exc:
        print(f"check failed: {exc}", file=sys.stderr)
        return 1
    except Terminated as exc:          # SIGTERM, SIGHUP: ended as Ctrl-C ends it
        line = interrupted_line(args).replace("interrupted", f"terminated ({exc.name})", 1)
        print(line, file=sys.stderr)
        return 128 + exc.signum
    except KeyboardInterrupt:
        print(interrupted_line(args), file=sys.stderr)
        return 130
    except ModuleNotFoundError as exc:
        extra = OPTIONAL_LIBRARIES.get((exc.name or "").split(".")[0])
        if extra is None:
            raise
        print(f"error: `{args.command}` needs {exc.name.split('.')[0]}, which an install "
              f"without the '{extra}' extra leaves out: pip install 'shiphandling[{extra}]' "
              "(or '[all]')", file=sys.stderr)
        return 2
    except (ValueError, OSError) as exc:    # a KeyError is a bug: its traceback shows
        if not is_user_error(exc):          # and so is a ValueError of numpy or scipy
            raise
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

