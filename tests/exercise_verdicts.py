"""What the tests of tabq.exercises share: a check's verdict, read off its one printed line."""

import re


def verdict(capsys, check, *args, **kwargs):
    """The check's return value and its one printed line."""
    passed = check(*args, **kwargs)
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 1, lines
    assert isinstance(passed, bool)
    assert lines[0][0] == ("✓" if passed else "✗"), lines[0]
    return passed, lines[0]


def rejects(capsys, reason, check, *args, **kwargs):
    """The check says ✗, with ``reason`` (a regular expression) in its line."""
    passed, line = verdict(capsys, check, *args, **kwargs)
    assert not passed, line
    assert re.search(reason, line), line


def accepts(capsys, check, *args, **kwargs):
    """The check says ✓."""
    passed, line = verdict(capsys, check, *args, **kwargs)
    assert passed, line
