"""The command reference, generated from the argparse parsers themselves (so it cannot
drift from ``--help``): one section per command and subcommand, its ``--help`` text
verbatim. The docs build (docs/gen_reference.py, a MkDocs hook) writes it as
``reference/cli.md``; tests/test_docs.py checks that every command is in it."""

from __future__ import annotations

import argparse
import os

__all__ = ["command_parsers", "cli_reference_markdown"]

HELP_WIDTH = "100"
"""Columns argparse wraps to in the reference (fixed, so the page does not depend on the
terminal that built it)."""


def command_parsers(parser: argparse.ArgumentParser, prefix: str = ""):
    """``(command words, parser)`` for every subcommand below ``parser``, depth first, in
    the order ``--help`` lists them."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                words = f"{prefix} {name}".strip()
                yield words, sub
                yield from command_parsers(sub, words)


def cli_reference_markdown() -> str:
    """The whole reference page as Markdown."""
    from shiphandling.main import build_parser

    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = HELP_WIDTH
    try:
        top = build_parser()
        top.prog = "main.py"
        parts = ["# Command reference", "",
                 "Generated from the command-line parsers when the documentation is built: "
                 "each section is that command's `--help`, verbatim. Run a command as "
                 "`.venv/bin/python main.py COMMAND` from a checkout, or `shiphandling COMMAND` "
                 "where the package is installed. Exit codes: 0 ok, 1 a check failed (or a "
                 "trial was skipped), 2 bad input, 130 interrupted (Ctrl-C), 143 and 129 "
                 "for SIGTERM and SIGHUP, which end a command the same way.", "",
                 "## main.py", "", "```text", top.format_help().rstrip(), "```", ""]
        for words, sub in command_parsers(top):
            sub.prog = f"main.py {words}"
            parts += [f"## {words}", "", "```text", sub.format_help().rstrip(), "```", ""]
        return "\n".join(parts)
    finally:
        if old is None:
            os.environ.pop("COLUMNS", None)
        else:
            os.environ["COLUMNS"] = old
