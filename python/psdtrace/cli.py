"""The ``psdtrace`` command line. Each subcommand is a ``register(subparsers)`` in its module."""

from __future__ import annotations

import argparse
import sys
from typing import Callable, Sequence

from psdtrace import __version__


class UsageError(Exception):
    """A bad argument, config or input file: one line on stderr, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, no usage block, status 2
        raise UsageError(f"{self.prog}: {message}")


def _demo(args: argparse.Namespace) -> int:
    from psdtrace import demo

    return demo.run(args)


def _simulate(args: argparse.Namespace) -> int:
    from psdtrace import simulate

    return simulate.run_cli(args)


def _bench(args: argparse.Namespace) -> int:
    from psdtrace import bench

    return bench.run(args)


def _metrics(args: argparse.Namespace) -> int:
    from psdtrace import metrics_report

    return metrics_report.run_metrics(args)


def _compare(args: argparse.Namespace) -> int:
    from psdtrace import metrics_report

    return metrics_report.run_compare(args)


def _recover(args: argparse.Namespace) -> int:
    from psdtrace import recovery

    return recovery.run_cli(args)


def _plot(args: argparse.Namespace) -> int:
    from psdtrace import plotting

    return plotting.run_cli(args)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="psdtrace",
        description="Recover an unknown 2D contour by touch with encoders and an optical PSD.",
    )
    parser.add_argument("--version", action="version", version=f"psdtrace {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    demo = commands.add_parser("demo", help="run the main job on the embedded simulator")
    demo.add_argument("--output", default="demo-output", help="output directory (default: %(default)s)")
    demo.add_argument("--seed", type=int, default=1, help="random seed (default: %(default)s)")
    demo.add_argument("--fast", action="store_true", help="simulate the PSD at the chain's output rate (quicker)")
    demo.set_defaults(handler=_demo)

    sim = commands.add_parser("simulate", help="run an experiment on the simulated plant, record it (HDF5)")
    sim.add_argument("config", metavar="CONFIG.toml", help="run configuration (see the README)")
    sim.add_argument("--output", required=True, metavar="RUN.h5", help="recording to write")
    sim.set_defaults(handler=_simulate)

    recover = commands.add_parser("recover", help="recover the contour of a recording (encoder or PSD path)")
    recover.add_argument("recording", metavar="RUN.h5", help="recording (psdtrace simulate or a hardware run)")
    from psdtrace.recovery import METHODS

    recover.add_argument("--method", required=True, choices=list(METHODS), help="which path to recover")
    recover.add_argument("--calibration", metavar="CAL.json", help="calibration map (default: the recording's own)")
    recover.add_argument("--output", required=True, metavar="CONTOUR.csv", help="contour to write (header y,z, metres)")
    recover.set_defaults(handler=_recover)

    plot = commands.add_parser("plot", help="figures of a recording: contours, timeline, calibration residuals")
    plot.add_argument("recording", metavar="RUN.h5", help="recording")
    plot.add_argument("--output", required=True, metavar="FIG.png",
                      help="contour figure; the timeline goes to FIG_timeline.png, residuals to FIG_calibration.png")
    plot.add_argument("--calibration", metavar="CAL.json", help="calibration map (default: the recording's own)")
    plot.set_defaults(handler=_plot)

    from psdtrace.bench import BENCHMARKS

    bench = commands.add_parser("bench", help="benchmarks: C++ core against the NumPy/SciPy way")
    bench.add_argument("names", nargs="*", metavar="NAME", help=f"one of {', '.join(BENCHMARKS)} (default: all)")
    bench.add_argument("--json", metavar="FILE", help="write (merge) results into this JSON file")
    bench.add_argument("--quick", action="store_true", help="smaller problem sizes, for a smoke run")
    bench.set_defaults(handler=_bench)

    metrics = commands.add_parser("metrics", help="metrics of a recovered contour against the true one")
    metrics.add_argument("contour", help="recovered contour CSV (header y,z, metres)")
    metrics.add_argument("--truth", required=True, help="true contour CSV (header y,z, metres)")
    metrics.add_argument("--json", action="store_true", help="print JSON in metres instead of a table in mm")
    metrics.set_defaults(handler=_metrics)

    compare = commands.add_parser("compare", help="signed deviation of a recovered contour along a target")
    compare.add_argument("contour", help="recovered contour CSV (header y,z, metres)")
    compare.add_argument("--target", required=True, help="target contour CSV (header y,z, metres)")
    from psdtrace import _core

    default_tolerance = _core.TargetDeviationOptions().tolerance
    compare.add_argument("--tolerance", type=float, help=f"allowed |deviation| [m] (default {default_tolerance:g})")
    compare.add_argument("--merge-gap", type=float, help="merge same-kind intervals closer than this [m] (default 0)")
    compare.add_argument("--plot", metavar="PNG", help="write the comparison figure to this file")
    compare.add_argument("--json", action="store_true", help="print JSON in metres instead of text in mm")
    compare.set_defaults(handler=_compare)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        handler: Callable[[argparse.Namespace], int] | None = getattr(args, "handler", None)
        if handler is None:
            parser.print_help()
            return 2
        return int(handler(args) or 0)
    except UsageError as error:
        print(error, file=sys.stderr)
        return 2
    except (ValueError, TypeError, FileNotFoundError, KeyError) as error:
        print(f"psdtrace: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("psdtrace: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
