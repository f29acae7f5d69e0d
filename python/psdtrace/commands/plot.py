"""``psdtrace plot run.h5 --output fig.png``: figures of a recording."""

from __future__ import annotations

import argparse


def register(commands) -> None:
    plot = commands.add_parser("plot", help="figures of a recording: contours, timeline, calibration residuals")
    plot.add_argument("recording", metavar="RUN.h5", help="recording")
    plot.add_argument("--output", required=True, metavar="FIG.png",
                      help="contour figure; the timeline goes to FIG_timeline.png, residuals to FIG_calibration.png")
    plot.add_argument("--calibration", metavar="CAL.json", help="calibration map (default: the recording's own)")
    plot.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import plotting
    from psdtrace import recording as recording_module
    from psdtrace import recovery

    run_recording = recording_module.load(args.recording)
    calibration = recovery.calibration_of(run_recording, args.calibration) if args.calibration else None
    for written in plotting.plot_recording(run_recording, args.output, calibration):
        print(f"wrote {written}")
    return 0
