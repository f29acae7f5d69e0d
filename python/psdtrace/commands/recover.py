"""``psdtrace recover run.h5 --method M --output contour.csv``: a recording's recovered contour."""

from __future__ import annotations

import argparse


def register(commands) -> None:
    from psdtrace.recovery import METHODS

    recover = commands.add_parser("recover", help="recover the contour of a recording (encoder or PSD path)")
    recover.add_argument("recording", metavar="RUN.h5", help="recording (psdtrace simulate or a hardware run)")
    recover.add_argument("--method", required=True, choices=list(METHODS), help="which path to recover")
    recover.add_argument("--calibration", metavar="CAL.json", help="calibration map (default: the recording's own)")
    recover.add_argument("--output", required=True, metavar="CONTOUR.csv", help="contour to write (header y,z, metres)")
    recover.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import recording as recording_module
    from psdtrace import recovery
    from psdtrace.contour_io import write_contour_csv

    if args.method not in recovery.METHODS:
        raise ValueError(f"--method must be one of {', '.join(recovery.METHODS)} (got {args.method!r})")
    if args.calibration is not None and args.method not in recovery.NEEDS_CALIBRATION:
        raise ValueError(f"--calibration applies to --method {', '.join(sorted(recovery.NEEDS_CALIBRATION))}; "
                         f"the {args.method} path uses no PSD")
    from psdtrace import safe_write

    inputs = (args.recording, args.calibration)
    safe_write.check_output(args.output, inputs, "contour file")
    run_recording = recording_module.load(args.recording)
    calibration = (recovery.calibration_of(run_recording, args.calibration)
                   if args.method in recovery.NEEDS_CALIBRATION else None)
    path = recovery.recover(run_recording, args.method, calibration=calibration)
    if len(path.contour) < 2:
        raise ValueError(f"{args.recording}: no contact with the contour was recorded (nothing to recover)")
    write_contour_csv(args.output, path.contour, inputs=inputs)
    spacing = recovery.arc_length(path.contour)[-1] / (len(path.contour) - 1)
    print(f"{args.method} path: {len(path.contact_points)} contact points -> {len(path.contour)} points "
          f"{1e3 * spacing:.3g} mm apart along the path; wrote {args.output}")
    return 0
