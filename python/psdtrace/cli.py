"""The ``psdtrace`` entry point; the command line itself is :mod:`psdtrace.commands`."""

from __future__ import annotations

from psdtrace.commands import build_parser, main
from psdtrace.errors import UsageError

__all__ = ["UsageError", "build_parser", "main"]

if __name__ == "__main__":
    raise SystemExit(main())
