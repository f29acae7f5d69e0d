"""psdtrace's own error types. The CLI maps these (and ValueError/OSError from bad input) to one
line and an exit status; anything else is a bug and raises."""

from __future__ import annotations


class PsdtraceError(Exception):
    """Base of psdtrace's own errors: a message for the user, one line."""


class UsageError(PsdtraceError):
    """A bad argument, config or input file: one line on stderr, exit status 2."""


class InputError(PsdtraceError, ValueError):
    """A bad input file or value (a config, a contour or points CSV, a log): one line naming the
    file and, where it has them, the section, key or line. Also a ValueError."""


__all__ = ["InputError", "PsdtraceError", "UsageError"]
