"""psdtrace's own error types. The CLI maps these (and ValueError/OSError from bad input) to one
line and an exit status; anything else is a bug and raises."""

from __future__ import annotations


class PsdtraceError(Exception):
    """Base of psdtrace's own errors: a message for the user, one line."""


class UsageError(PsdtraceError):
    """A bad argument, config or input file: one line on stderr, exit status 2."""


__all__ = ["PsdtraceError", "UsageError"]
