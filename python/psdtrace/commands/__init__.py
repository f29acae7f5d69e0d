"""The ``psdtrace`` command line: one module per subcommand, each with ``register(commands)``
(its argparse parser) and ``run(args)`` (its handler). The library never imports this package."""

from __future__ import annotations

import argparse
import sys
from typing import Callable, Sequence

from psdtrace import __version__
from psdtrace.errors import PsdtraceError, UsageError

#: subcommand modules in the order ``psdtrace --help`` lists them
COMMANDS = ("demo", "calibrate", "simulate", "recover", "plot", "config", "emulate", "run", "convert", "bench",
            "metrics", "compare", "export", "toolpath", "sweep", "sweep_plot")


class Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block) and exit status 2."""

    def error(self, message: str):  # type: ignore[override]
        raise UsageError(f"{self.prog}: {message}")


def length_type(name: str, maximum: float | None = None, allow_zero: bool = True,
                minimum: float = 0.0) -> Callable[[str], float]:
    """An argparse ``type=`` for a length option: ``psdtrace.units.parse_length`` (``0.5mm``,
    ``500um``, a bare number = metres) with the option's name, smallest and largest sensible
    value; a bad value is argparse's one-line error (exit status 2)."""
    from psdtrace.units import parse_length

    def parse(text: str) -> float:
        try:
            return parse_length(text, name=name, minimum=minimum, maximum=maximum, allow_zero=allow_zero)
        except ValueError as error:
            raise argparse.ArgumentTypeError(str(error)) from None

    parse.__name__ = "length"
    return parse


def build_parser() -> argparse.ArgumentParser:
    import importlib

    parser = Parser(
        prog="psdtrace",
        description="Recover an unknown 2D contour by touch with encoders and an optical PSD.",
    )
    parser.add_argument("--version", action="version", version=f"psdtrace {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    for name in COMMANDS:
        module = importlib.import_module(f"psdtrace.commands.{name}")
        module.register(commands)
    return parser


#: options whose value is a range that may start with a minus sign (``--zoom -40:20``)
RANGE_OPTIONS = ("--zoom", "--field")


def join_range_values(argv: Sequence[str]) -> list[str]:
    """``--zoom -40:20`` as ``--zoom=-40:20`` (argparse would take ``-40:20`` for an option)."""
    out: list[str] = []
    tokens = list(argv)
    index = 0
    while index < len(tokens):
        token = tokens[index]
        following = tokens[index + 1] if index + 1 < len(tokens) else None
        negative = following is not None and following[:1] == "-" and (following[1:2].isdigit() or (
            following[1:2] == "." and following[2:3].isdigit()))
        if token in RANGE_OPTIONS and negative:
            out.append(f"{token}={following}")
            index += 2
            continue
        out.append(token)
        index += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run one subcommand; bad input is one line on stderr and exit status 2, a bug raises."""
    parser = build_parser()
    try:
        args = parser.parse_args(join_range_values(sys.argv[1:] if argv is None else argv))
        handler: Callable[[argparse.Namespace], int] | None = getattr(args, "handler", None)
        if handler is None:
            parser.print_help()
            return 2
        return int(handler(args) or 0)
    except KeyboardInterrupt:
        print("psdtrace: interrupted", file=sys.stderr)
        return 130
    except UsageError as error:
        print(error, file=sys.stderr)
        return 2
    except (PsdtraceError, ValueError, FileNotFoundError, FileExistsError) as error:
        print(f"psdtrace: error: {error}", file=sys.stderr)
        return 2
    except OSError as error:  # a path that cannot be read or written: one line
        import errno

        detail = f"{error.filename}: {error.strerror}" if error.filename and error.strerror else str(error)
        print(f"psdtrace: error: {detail}", file=sys.stderr)
        return 1 if error.errno in (errno.ENOSPC, errno.EDQUOT) else 2
