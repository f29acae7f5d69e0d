"""``psdtrace emulate [--pty | --port DEV] [CONFIG.toml]``: the simulated plant behind the protocol."""

from __future__ import annotations

import argparse
import contextlib
import sys

from psdtrace import _core


def register(commands) -> None:
    emulate = commands.add_parser("emulate", help="serve the simulated plant over a pty or a serial port, as a device")
    emulate.add_argument("config", nargs="?", metavar="CONFIG.toml", help="run configuration (default: the defaults)")
    where = emulate.add_mutually_exclusive_group()
    where.add_argument("--pty", action="store_true", help="serve a new pty; its path is the first output line (default)")
    where.add_argument("--port", metavar="DEV", help="serve this serial port instead")
    emulate.add_argument("--force-limit", type=float, metavar="N",
                         help="device force hard limit [N] (default: 90%% of the sensor range)")
    emulate.add_argument("--watchdog-periods", type=int, metavar="K",
                         help="stop the motors after K control periods without a command (default: "
                              f"{_core.SerialOptions().watchdog_periods}, the default [serial] watchdog_periods)")
    emulate.add_argument("--realtime", action="store_true", help="serve under SCHED_FIFO when permitted (steadier periods)")
    emulate.add_argument("--lockstep", action="store_true",
                         help="start each control period when the host's command arrives, not on the clock "
                              "(reproducible runs)")
    emulate.add_argument("--no-workpiece", action="store_true",
                         help="the contour taken off the table (for the arm-carried calibration)")
    emulate.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Serve until interrupted. With ``--pty`` (the default) the first output line is the pty path."""
    from psdtrace.hardware import emulator
    from psdtrace.hardware.link import LinkError
    from psdtrace.hardware.realtime import realtime_scheduling
    from psdtrace.hardware.sim_plant import SimulatedPlant

    plant = SimulatedPlant(args.config, workpiece=not args.no_workpiece)
    unset = {"watchdog_periods": args.watchdog_periods} if args.watchdog_periods is not None else {}
    options = emulator.EmulatorOptions(**unset, force_limit_adc=plant.force_limit_adc(args.force_limit),
                                       lockstep=bool(args.lockstep))
    try:
        from psdtrace.hardware.experiment import steady_host_loop

        # --realtime: SCHED_FIFO, and the same guard as the host's loop (no GC pause, memory locked,
        # a short GIL switch interval)
        with realtime_scheduling(60) if args.realtime else contextlib.nullcontext(False), \
                steady_host_loop() if args.realtime else contextlib.nullcontext(False):
            if args.port is not None:  # "" is a (missing) port, not the pty
                emulator.serve_port(plant, args.port, options, out=sys.stderr)
            else:
                emulator.serve_pty(plant, options)
    except LinkError as error:
        raise ValueError(str(error)) from None
    return 0
