"""What `main.py` turns into a one-line error (exit 2) and what it lets through (issue 30
item 5): a user's mistake is a ValueError or OSError with a message; a KeyError is a bug
in the project and must show its traceback, not `error: 'x'`."""
import pytest

import shiphandling.cli.trials as trials_cli
from shiphandling.main import main


def test_a_value_error_is_one_line_and_exit_2(monkeypatch, capsys):
    def refuse(args):
        raise ValueError("--ship: unknown ship 'X'")

    monkeypatch.setattr(trials_cli, "cmd_trials_list", refuse)
    assert main(["trials", "list", "somewhere"]) == 2
    assert capsys.readouterr().err == "error: --ship: unknown ship 'X'\n"


def test_a_key_error_is_not_hidden_as_a_user_error(monkeypatch):
    def bug(args):
        return {}["missing"]

    monkeypatch.setattr(trials_cli, "cmd_trials_list", bug)
    with pytest.raises(KeyError, match="missing"):
        main(["trials", "list", "somewhere"])
