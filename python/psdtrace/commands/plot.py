"""``psdtrace plot run.h5 --output fig.png [--methods encoder,psd,fused] [--zoom Y0:Y1]``:
figures of a recording (zoom in mm)."""

from __future__ import annotations

import argparse


def register(commands) -> None:
    plot = commands.add_parser("plot", help="figures of a recording: contours, timeline, calibration residuals")
    plot.add_argument("recording", metavar="RUN.h5", help="recording")
    plot.add_argument("--output", required=True, metavar="FIG.png",
                      help="contour figure; the timeline goes to FIG_timeline.png, residuals to FIG_calibration.png")
    plot.add_argument("--calibration", metavar="CAL.json", help="calibration map (default: the recording's own)")
    plot.add_argument("--truth", metavar="CONTOUR.csv",
                      help="true contour to draw (header y,z, metres; default: the recording's own, if simulated)")
    plot.add_argument("--methods", metavar="M1,M2",
                      help="paths to draw, comma-separated: encoder, psd, fused (default: every one the recording allows)")
    plot.add_argument("--zoom", metavar="Y0:Y1", help="draw only y from Y0 to Y1, in mm (e.g. -20:5)")
    plot.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import plotting
    from psdtrace import recording as recording_module
    from psdtrace import recovery

    from psdtrace import safe_write

    inputs = (args.recording, args.calibration, args.truth)
    for target in (args.output, plotting.suffixed(args.output, "timeline"), plotting.suffixed(args.output, "calibration")):
        safe_write.check_output(target, inputs, "figure")
    zoom = plotting.parse_zoom(args.zoom) if args.zoom else None
    methods = [m.strip() for m in args.methods.split(",") if m.strip()] if args.methods is not None else None
    if methods == []:
        raise ValueError(f"--methods: no method given (got {args.methods!r}; e.g. encoder,psd,fused)")
    run_recording = recording_module.load(args.recording)
    calibration = recovery.calibration_of(run_recording, args.calibration) if args.calibration is not None else None
    truth = None
    if args.truth is not None:
        from psdtrace.contour_io import read_contour_csv

        truth = read_contour_csv(args.truth)
    for written in plotting.plot_recording(run_recording, args.output, calibration, truth=truth, methods=methods,
                                           zoom=zoom):
        print(f"wrote {written}")
    return 0
