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


def _calibrate(args: argparse.Namespace) -> int:
    from psdtrace import calibration

    return calibration.run(args)


def _simulate(args: argparse.Namespace) -> int:
    from psdtrace import simulate

    return simulate.run_cli(args)


def _emulate(args: argparse.Namespace) -> int:
    from psdtrace.hardware import emulator

    return emulator.run_cli(args)


def _run(args: argparse.Namespace) -> int:
    from psdtrace.hardware import experiment

    return experiment.run_cli(args)


def _convert(args: argparse.Namespace) -> int:
    from psdtrace.hardware import experiment

    return experiment.convert_cli(args)


def _config(args: argparse.Namespace) -> int:
    from psdtrace import config, robot_description

    if args.check:
        kind = robot_description.check_file(args.check)
        print(f"{args.check}: ok ({kind})")
        return 0
    if args.hardware or args.from_config:
        if args.from_config:
            description = robot_description.robot_from_simulation(config.load(args.from_config))
        else:
            description = robot_description.preset(args.preset)
        print(description.to_toml(), end="")
        return 0
    print(config.defaults_toml(args.preset), end="")
    return 0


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

    calibrate = commands.add_parser("calibrate", help="fit the PSD camera calibration map to u,v,y,z points")
    calibrate.add_argument("points", metavar="POINTS.csv", nargs="?",
                           help="calibration points, header u,v,y,z [m] (optional weight)")
    calibrate.add_argument("--simulate", metavar="CONFIG.toml",
                           help="instead: run the simulated board procedure on this config's camera")
    calibrate.add_argument("--output", required=True, metavar="FILE", help="calibration map to write (JSON)")
    calibrate.add_argument("--loss", help="linear, huber or cauchy (default: huber)")
    calibrate.add_argument("--loss-scale", type=float, metavar="S", help="robust loss scale [m] (scipy's f_scale)")
    calibrate.add_argument("--no-prune", action="store_true", help="keep every term (no held-out pruning)")
    calibrate.add_argument("--holdout-fraction", type=float, metavar="F", help="share of points held out for pruning")
    calibrate.add_argument("--seed", type=int, help="seed of the held-out split")
    calibrate.set_defaults(handler=_calibrate)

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

    cfg = commands.add_parser("config", help="print every config key at its default, or check a config file")
    cfg.add_argument("--preset", default="paper", choices=["paper", "typical"], help="robot preset (default: %(default)s)")
    cfg.add_argument("--check", metavar="FILE.toml", help="validate a simulation config or a robot description instead")
    cfg.add_argument("--hardware", action="store_true",
                     help="print a robot description (ROBOT.toml for psdtrace run) instead, each key with unit and meaning")
    cfg.add_argument("--from", dest="from_config", metavar="SIM.toml",
                     help="with --hardware: the description a simulation config implies (nominal values only)")
    cfg.set_defaults(handler=_config)

    emulate = commands.add_parser("emulate", help="serve the simulated plant over a pty or a serial port, as a device")
    emulate.add_argument("config", nargs="?", metavar="CONFIG.toml", help="run configuration (default: the defaults)")
    where = emulate.add_mutually_exclusive_group()
    where.add_argument("--pty", action="store_true", help="serve a new pty; its path is the first output line (default)")
    where.add_argument("--port", metavar="DEV", help="serve this serial port instead")
    emulate.add_argument("--force-limit", type=float, metavar="N", help="device force hard limit [N] (default: 90%% of the sensor range)")
    emulate.add_argument("--watchdog-periods", type=int, default=2, metavar="K",
                         help="stop the motors after K control periods without a command (default: %(default)s)")
    emulate.add_argument("--realtime", action="store_true", help="serve under SCHED_FIFO when permitted (steadier periods)")
    emulate.add_argument("--lockstep", action="store_true",
                         help="start each control period when the host's command arrives, not on the clock (reproducible runs)")
    emulate.set_defaults(handler=_emulate)

    run = commands.add_parser("run", help="run the experiment on a device over a serial port, record it (raw log + HDF5)")
    run.add_argument("config", metavar="ROBOT.toml",
                     help="robot description (docs/robot.md), or a simulation config (the description it implies); must match the device")
    run.add_argument("--port", required=True, metavar="DEV", help="serial port of the device (/dev/ttyACM0, /dev/pts/N)")
    run.add_argument("--output", required=True, metavar="RUN.h5", help="recording to write")
    run.add_argument("--log", metavar="PATH", help="raw log of the frames received (default: RUN.psdlog beside RUN.h5)")
    run.add_argument("--force-limit", type=float, metavar="N",
                     help="host-side stop on any force channel beyond N newtons (default: 90%% of the sensor range)")
    run.add_argument("--overwrite", action="store_true", help="replace existing raw logs")
    run.add_argument("--realtime", action="store_true", help="run the control loop under SCHED_FIFO when permitted")
    run.add_argument("--calibration", metavar="MAP.json", help="the PSD camera's calibration map, kept with the recording")
    run.set_defaults(handler=_run)

    convert = commands.add_parser("convert", help="rebuild a run's HDF5 recording from its raw log (.psdlog)")
    convert.add_argument("log", metavar="RUN.psdlog", help="raw log written by psdtrace run")
    convert.add_argument("--output", required=True, metavar="RUN.h5", help="recording to write")
    convert.add_argument("--config", metavar="CONFIG.toml", help="run configuration (default: the one saved beside the log)")
    convert.add_argument("--calibration", metavar="MAP.json", help="calibration map (default: the run's, if it had one)")
    convert.set_defaults(handler=_convert)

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
    except (RuntimeError, OSError) as error:  # the serial link and files: one line, status 2
        from psdtrace.hardware.link import LinkError

        if isinstance(error, (LinkError, FileExistsError)):
            print(f"psdtrace: error: {error}", file=sys.stderr)
            return 2
        raise


if __name__ == "__main__":
    raise SystemExit(main())
