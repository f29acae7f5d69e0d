"""psdtrace's own error types. The CLI maps these (and ValueError/OSError from bad input) to one
line and an exit status; anything else is a bug and raises."""

from __future__ import annotations

import sys


class PsdtraceError(Exception):
    """Base of psdtrace's own errors: a message for the user, one line."""


class UsageError(PsdtraceError):
    """A bad argument, config or input file: one line on stderr, exit status 2."""


class InputError(PsdtraceError, ValueError):
    """A bad input file or value (a config, a contour or points CSV, a log): one line naming the
    file and, where it has them, the section, key or line. Also a ValueError."""


_SAID: set = set()


def deprecated(message: str, once: bool = False) -> None:
    """One line on stderr for an old spelling that still works (removed in the next release):
    ``psdtrace: deprecated: <message>``; ``once``: only the first time this message is said in
    the process (an old name read per tick; the bindings' ``deprecated_once`` calls this)."""
    if once:
        if message in _SAID:
            return
        _SAID.add(message)
    print(f"psdtrace: deprecated: {message}", file=sys.stderr)


__all__ = ["InputError", "PsdtraceError", "UsageError", "deprecated"]
