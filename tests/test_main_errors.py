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


def _caught(fn):
    try:
        fn()
    except Exception as exc:      # noqa: BLE001 - the exception itself is the result
        return exc
    raise AssertionError("no exception")


def test_a_library_value_error_is_a_bug_and_shows_its_traceback(monkeypatch):
    """main.py turned every ValueError into `error: ...`: numpy's 'cannot reshape array'
    from a bug read like a user's mistake. Only the project's own ``raise`` is one."""
    import numpy as np

    def bug(args):
        return np.zeros(3).reshape(2)

    monkeypatch.setattr(trials_cli, "cmd_trials_list", bug)
    with pytest.raises(ValueError, match="reshape"):
        main(["trials", "list", "somewhere"])


def test_user_errors_and_bugs_are_told_apart():
    import json
    import tomllib

    import numpy as np
    from scipy import signal

    from shiphandling.cli.common import _floats
    from shiphandling.cli.user_errors import is_user_error
    from shiphandling.shipdata.ships import load_ship

    user = [_caught(lambda: _floats("x", "--durations")),             # a plain ValueError
            _caught(lambda: load_ship("NOPE")),                        # ShipParamError
            _caught(lambda: open("/no/such/file")),                    # OSError
            _caught(lambda: tomllib.loads("x = [")),                   # a file that does not parse
            _caught(lambda: json.loads("{"))]
    bugs = [_caught(lambda: np.zeros(3).reshape(2)),                   # numpy, from C
            _caught(lambda: signal.csd(np.zeros(8), np.zeros(8), nperseg=-1)),   # scipy
            _caught(lambda: int("seven")),                             # a call, not a raise
            _caught(lambda: {}["k"])]
    assert [is_user_error(e) for e in user] == [True] * len(user)
    assert [is_user_error(e) for e in bugs] == [False] * len(bugs)
