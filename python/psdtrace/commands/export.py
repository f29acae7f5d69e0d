"""``psdtrace export INPUT --format dxf|svg|csv|mcap --output FILE``: a contour (CSV or DXF) as
DXF, SVG or CSV for CAD/CAM programs; a recording (HDF5) as MCAP for robotics viewers."""

from __future__ import annotations

import argparse
import os

CONTOUR_FORMATS = ("dxf", "svg", "csv")
RECORDING_FORMATS = ("mcap",)


def register(commands) -> None:
    from psdtrace.commands._cad_options import add_cad_arguments

    export = commands.add_parser("export", help="a contour as DXF/SVG/CSV, or a recording as MCAP (Foxglove)")
    export.add_argument("input", metavar="INPUT",
                        help="contour (CSV y,z in metres, or a DXF drawing) or a recording (RUN.h5, for mcap)")
    export.add_argument("--format", choices=CONTOUR_FORMATS + RECORDING_FORMATS,
                        help="output format (default: from the --output extension)")
    export.add_argument("--output", required=True, metavar="FILE", help="file to write")
    export.add_argument("--dxf-version", choices=("R2000", "R12"), default="R2000",
                        help="R2000: one LWPOLYLINE, $INSUNITS = 4 (default); R12: one 2D POLYLINE (R12 has "
                             "neither LWPOLYLINE nor $INSUNITS), millimetres")
    export.add_argument("--every", type=int, default=1, metavar="N",
                        help="mcap: keep every N-th tick and PSD sample (default: all)")
    export.add_argument("--calibration", metavar="CAL.json",
                        help="mcap: calibration map for the PSD estimate (default: the recording's own)")
    add_cad_arguments(export, "INPUT")
    export.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    fmt = args.format or os.path.splitext(args.output)[1].lower().lstrip(".")
    if fmt not in CONTOUR_FORMATS + RECORDING_FORMATS:
        raise ValueError(f"--format: give one of {', '.join(CONTOUR_FORMATS + RECORDING_FORMATS)} "
                         f"(the extension of {args.output} does not say)")
    # an option of another format would be silently ignored: refused instead
    given = {"--layer": bool(args.layer), "--flip": args.flip, "--every": args.every != 1,
             "--calibration": bool(args.calibration), "--dxf-version": args.dxf_version != "R2000"}
    applies = {"--layer": CONTOUR_FORMATS, "--flip": CONTOUR_FORMATS, "--every": RECORDING_FORMATS,
               "--calibration": RECORDING_FORMATS, "--dxf-version": ("dxf",)}
    for option, formats in applies.items():
        if given[option] and fmt not in formats:
            raise ValueError(f"{option} applies to --format {' or '.join(formats)}, not {fmt}")
    if fmt in RECORDING_FORMATS:
        return _mcap(args)
    from psdtrace.commands._cad_options import read_contour
    from psdtrace.contour_export import export_contour

    points = read_contour(args.input, args)
    export_contour(points, args.output, fmt, dxf_version=args.dxf_version, title=os.path.basename(args.input),
                   inputs=(args.input,))
    detail = {"dxf": f"DXF {args.dxf_version}, one {'LWPOLYLINE' if args.dxf_version == 'R2000' else 'POLYLINE'} in mm",
              "svg": "SVG in mm, z up", "csv": "CSV y,z in metres"}[fmt]
    print(f"{args.input}: {len(points)} points -> {args.output} ({detail})")
    return 0


def _mcap(args: argparse.Namespace) -> int:
    from psdtrace import recording as recording_module
    from psdtrace import viewer

    from psdtrace import safe_write

    if args.every < 1:
        raise ValueError(f"--every must be >= 1 (got {args.every})")
    safe_write.check_output(args.output, (args.input, args.calibration), "MCAP file")
    run = recording_module.load(args.input)
    calibration = None
    if args.calibration:
        from psdtrace import calibration as calibration_module

        calibration = calibration_module.load(args.calibration)
    counts = viewer.export_mcap(run, args.output, every=args.every, calibration=calibration,
                                inputs=(args.input, args.calibration))
    truth = " and the true contour" if counts.get("truth", True) else " (a hardware run: no true contour)"
    print(f"{args.input}: {counts['ticks']} ticks, {counts['psd_samples']} PSD samples, {counts['paths']} recovered "
          f"path(s){truth} -> {args.output} (MCAP, Foxglove schemas)")
    return 0
