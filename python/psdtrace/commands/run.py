"""``psdtrace run ROBOT.toml --port DEV --output run.h5``: the experiment on a device, from the
robot description alone (a simulation config given instead: the description it implies). Exit 0
when the run reached the end of travel, 3 on every other end with the reason on one line."""

from __future__ import annotations

import argparse
import contextlib


def register(commands) -> None:
    run_parser = commands.add_parser("run", help="run the experiment on a device over a serial port, "
                                                 "record it (raw log + HDF5)")
    run_parser.add_argument("config", metavar="ROBOT.toml",
                            help="robot description (docs/robot.md), or a simulation config (the description it implies); "
                                 "must match the device")
    run_parser.add_argument("--port", required=True, metavar="DEV", help="serial port of the device (/dev/ttyACM0, /dev/pts/N)")
    run_parser.add_argument("--output", required=True, metavar="RUN.h5", help="recording to write")
    run_parser.add_argument("--log", metavar="PATH", help="raw log of the frames received (default: RUN.psdlog beside RUN.h5)")
    run_parser.add_argument("--force-limit", type=float, metavar="N",
                            help="host-side stop on any force channel beyond N newtons (default: 90%% of the sensor range)")
    run_parser.add_argument("--overwrite", action="store_true",
                            help="replace an existing recording and raw logs (only once the new run has started)")
    run_parser.add_argument("--realtime", action="store_true", help="run the control loop under SCHED_FIFO when permitted")
    run_parser.add_argument("--calibration", metavar="MAP.json", help="the PSD camera's calibration map, kept with the recording")
    run_parser.add_argument("--no-preflight", action="store_true",
                            help="skip the LED-off dark offsets and force tare at the start "
                                 "(for bit-for-bit comparisons with psdtrace simulate)")
    from psdtrace.commands._live import add_live_arguments

    add_live_arguments(run_parser)
    run_parser.set_defaults(handler=run)


def load_calibration(path):
    """The calibration map of ``--calibration``, or None."""
    if path is None:
        return None
    from psdtrace import calibration as calibration_module

    return calibration_module.load(path)


def run(args: argparse.Namespace) -> int:
    import sys

    from psdtrace.hardware.experiment import EXIT_FAULT, host_description, log_paths, run_experiment
    from psdtrace.hardware.protocol import StopReason
    from psdtrace.hardware.realtime import realtime_scheduling

    from psdtrace.commands._live import open_live

    cfg = host_description(args.config)
    calibration = load_calibration(args.calibration)
    robot_hash = getattr(calibration, "robot_hash", None)
    if robot_hash:
        from psdtrace.arm_procedure import description_hash

        if robot_hash != description_hash(cfg.text or ""):
            import sys

            print(f"psdtrace: warning: {args.calibration} was calibrated with another robot description than "
                  f"{args.config} (robot_hash differs)", file=sys.stderr)
    simulation = getattr(cfg, "simulation", None)  # a simulation config knows the contour
    live = open_live(args, contour=simulation.contour_points if simulation is not None else None,
                     calibration=calibration)
    try:
        with realtime_scheduling(50) if args.realtime else contextlib.nullcontext(False):
            outcome = run_experiment(cfg, args.port, args.output, log=args.log, force_limit=args.force_limit,
                                     overwrite=args.overwrite, calibration=calibration,
                                     inputs=(args.config, args.calibration), preflight=not args.no_preflight,
                                     live=live)
        recording = outcome.recording
        if live is not None and recording is not None and len(recording["telemetry"]["time"]):
            from psdtrace.viewer import recovered_paths  # every recovered path, at the end

            live.lines(float(recording["telemetry"]["time"][-1]),
                       {f"path/{name}": points for name, points in recovered_paths(recording).items()})
    finally:
        if live is not None:
            live.close()
    recording, result, status = outcome
    confirmed = " (confirmed)" if result.stop_confirmed else " (not confirmed by the device)"
    if result.reason == StopReason.FINISHED and not result.error:
        why = recording.attrs["end_reason"] if recording is not None else "finished"
    else:
        why = f"{result.reason_name.lower()}: {result.detail}"
    if recording is None:  # the raw log is kept; the note says how to convert it
        print(f"end: {why}; motors stopped{confirmed}", flush=True)
        print(f"psdtrace: error: {outcome.note}", file=sys.stderr)
        return status
    attrs = recording.attrs
    ticks = len(recording["telemetry"]["time"])
    print(f"ran {ticks} ticks ({attrs['device_seconds']:.2f} s of device time) in {attrs['wall_seconds']:.2f} s; "
          f"end: {why}; motors stopped{confirmed}; "
          f"link: {result.link_stats.get('errors', 0)} rejected frames, "
          f"{result.link_stats.get('sequence_gaps', 0)} sequence gaps")
    print(f"wrote {args.output} (raw log {log_paths(args.output, args.log)['received']})")
    if status == EXIT_FAULT:
        print(f"psdtrace: stopped: {why}", file=sys.stderr)
    return status
