"""``psdtrace compare CONTOUR.csv --target TARGET.csv``: signed deviation along a target."""

from __future__ import annotations

import argparse
import json
import math


def register(commands) -> None:
    from psdtrace import _core

    compare = commands.add_parser("compare", help="signed deviation of a recovered contour along a target")
    compare.add_argument("contour", help="recovered contour CSV (header y,z, metres)")
    compare.add_argument("--target", required=True, help="target contour: CSV (header y,z, metres) or a DXF drawing")
    default_tolerance = _core.TargetDeviationOptions().tolerance
    compare.add_argument("--tolerance", type=float, help=f"allowed |deviation| [m] (default {default_tolerance:g})")
    compare.add_argument("--merge-gap", type=float, help="merge same-kind intervals closer than this [m] (default 0)")
    compare.add_argument("--plot", metavar="PNG", help="write the comparison figure to this file")
    compare.add_argument("--json", action="store_true", help="print JSON in metres instead of text in mm")
    compare.add_argument("--report", metavar="DIR",
                         help="write the deviation report (figure, interval table, report.json) into DIR")
    compare.add_argument("--exaggerate", type=float, metavar="K",
                         help="report figure: draw the deviation K times larger along the normal (default: automatic)")
    from psdtrace.commands._cad_options import add_cad_arguments

    add_cad_arguments(compare, "the target")
    compare.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import metrics
    from psdtrace.contour_io import read_contour_csv
    from psdtrace.metrics_report import compare_summary, compare_text, plot_comparison

    from psdtrace.commands._cad_options import read_contour

    if args.plot:
        from psdtrace import safe_write

        safe_write.check_output(args.plot, (args.contour, args.target), "figure")
    recovered = read_contour_csv(args.contour)
    target = read_contour(args.target, args)  # CSV or a DXF drawing (--layer, --chord, --flip)
    if args.exaggerate is not None and not (math.isfinite(args.exaggerate) and args.exaggerate > 0):
        raise ValueError(f"--exaggerate must be a number > 0 (got {args.exaggerate:g})")
    options = {}
    if args.tolerance is not None:
        options["tolerance"] = args.tolerance
    if args.merge_gap is not None:
        options["merge_gap"] = args.merge_gap
    result = metrics.deviation_along_target(recovered, target, **options)
    summary = compare_summary(result)
    if args.plot:
        plot_comparison(recovered, target, result, args.plot, title=f"{args.contour} against {args.target}")
    if args.report:
        from psdtrace import report

        report.write_report(args.report, recovered, target, result, exaggeration=args.exaggerate,
                            sources={"recovered": args.contour, "target": args.target},
                            inputs=(args.contour, args.target), **options)
    if args.json:
        print(json.dumps(metrics.json_ready(summary), indent=2))
    else:
        print(compare_text(summary))
        if args.plot:
            print(f"figure written to {args.plot}")
        if args.report:
            print(f"report written to {args.report} (deviation.png, intervals.csv, report.json, report.md)")
    return 0
