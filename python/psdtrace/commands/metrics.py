"""``psdtrace metrics CONTOUR.csv --truth TRUTH.csv|RUN.h5``: a recovered contour against the
true one, over the traced span, against the truth as the tool's disc can touch it."""

from __future__ import annotations

import argparse
import json


def register(commands) -> None:
    from psdtrace.metrics import MATERIAL_SIDES
    from psdtrace.commands import length_type
    from psdtrace.units import LIMITS

    metrics = commands.add_parser("metrics", help="metrics of a recovered contour against the true one")
    metrics.add_argument("contour", help="recovered contour CSV (header y,z, metres)")
    metrics.add_argument("--truth", required=True,
                         help="true contour: a CSV (header y,z, metres), a DXF drawing or a recording (RUN.h5: its contour, "
                              "limited to the traced span, its tool radius as the probe radius)")
    metrics.add_argument("--traced-from", metavar="RUN.h5",
                         help="limit every metric to the span of the truth this run's tool traced")
    metrics.add_argument("--whole-truth", action="store_true",
                         help="compare with the whole truth even when a recording gives the traced span")
    metrics.add_argument("--corner-angle", type=float, metavar="DEG",
                         help="a truth vertex turning by more than DEG degrees is a corner (default 60)")
    metrics.add_argument("--probe-radius", type=length_type("--probe-radius", LIMITS["probe_radius"]), metavar="R",
                         help="compare with the truth as a disc of radius R touches it, e.g. 5mm "
                              "(default: the recording's tool radius, else 0 = the sharp truth)")
    metrics.add_argument("--material-side", choices=[s for s in MATERIAL_SIDES if s in ("below", "above")],
                         help="where the material is, for --probe-radius (default below)")
    metrics.add_argument("--json", action="store_true", help="print JSON in metres instead of a table in mm")
    from psdtrace.commands._cad_options import add_cad_arguments

    add_cad_arguments(metrics, "the truth")
    metrics.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import metrics
    from psdtrace.metrics_report import metrics_of_files, metrics_table, stretches_text

    from psdtrace.commands._cad_options import read_contour
    from psdtrace.metrics_report import _is_recording

    if _is_recording(args.truth):  # its contour, traced span and tool radius (read_truth)
        if args.layer or args.flip:
            which = "--layer applies only to a DXF drawing" if args.layer else "--flip applies to a contour CSV or DXF"
            raise ValueError(f"--truth {args.truth}: {which}, not a recording")
        truth_points = None
    else:  # a CSV or a DXF: --flip, and --layer, --chord, --join-tolerance of a drawing
        truth_points = read_contour(args.truth, args)
    values = metrics_of_files(args.contour, args.truth, traced_from=args.traced_from, corner_angle=args.corner_angle,
                              probe_radius=args.probe_radius, material_side=args.material_side or "below",
                              whole_truth=args.whole_truth, truth_points=truth_points)
    if args.json:
        print(json.dumps(metrics.json_ready(values), indent=2))
        return 0
    mm = 1e3
    print(f"{args.contour} against {args.truth} ({values['point_count']} points, truth {values['point_count_truth']} points)")
    span = values["span"]
    if values["traced"]:
        print(f"over the traced span only: arc length {span['start'] * mm:.2f} to {span['end'] * mm:.2f} mm along the truth")
    else:
        print(f"over the whole truth ({span['end'] * mm:.2f} mm long; --traced-from RUN.h5 limits it to what the tool traced)")
    if values["probe_radius"] > 0:
        print(f"truth as a probe of radius {values['probe_radius'] * mm:g} mm touches it (--probe-radius 0: the sharp truth)")
    else:
        print("sharp truth (probe radius 0)")
    if values["reversed"]:
        print("the contour runs against the truth: reversed for the Fréchet distance")
    print(metrics_table(values, args.corner_angle))
    for line in stretches_text(values["unreachable"], values["probe_radius"]):
        print(line)
    return 0
