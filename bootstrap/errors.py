"""Typed exceptions shared by every room of the package.

`BadInput` is what the CLI turns into exit code 2 with its one-line message: it is
raised at the boundary (catalog files, CLI options, log contents) before anything is
written.  Everything else that goes wrong is a `BootstrapError` (exit code 1).
"""

from __future__ import annotations


def shown(value: str) -> str:
    """An option's value as a one-line message shows it: as given, or quoted when it is empty or starts or ends
    with white space, so that the line still shows what was given (``--format '': must be one of ...``)."""
    return value if value and value.strip() == value else repr(value)


class BootstrapError(Exception):
    """Base class of the package's own failures."""


class BadInput(BootstrapError):
    """Invalid user input: a catalog file, a CLI option or a run's contents.

    The message is one line naming the file or option, the value and what is allowed.
    """


class ControlError(BootstrapError):
    """A bounded controller retry ran out (IK that does not converge, lost contact)."""
