"""``psdtrace compare CONTOUR.csv --target TARGET.csv``: signed deviation along a target."""

from __future__ import annotations

import argparse
import json


def register(commands) -> None:
    from psdtrace import _core

    compare = commands.add_parser("compare", help="signed deviation of a recovered contour along a target")
    compare.add_argument("contour", help="recovered contour CSV (header y,z, metres)")
    compare.add_argument("--target", required=True, help="target contour CSV (header y,z, metres)")
    default_tolerance = _core.TargetDeviationOptions().tolerance
    compare.add_argument("--tolerance", type=float, help=f"allowed |deviation| [m] (default {default_tolerance:g})")
    compare.add_argument("--merge-gap", type=float, help="merge same-kind intervals closer than this [m] (default 0)")
    compare.add_argument("--plot", metavar="PNG", help="write the comparison figure to this file")
    compare.add_argument("--json", action="store_true", help="print JSON in metres instead of text in mm")
    compare.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import metrics
    from psdtrace.contour_io import read_contour_csv
    from psdtrace.metrics_report import compare_summary, compare_text, plot_comparison

    if args.plot:
        from psdtrace import safe_write

        safe_write.check_output(args.plot, (args.contour, args.target), "figure")
    recovered = read_contour_csv(args.contour)
    target = read_contour_csv(args.target)
    options = {}
    if args.tolerance is not None:
        options["tolerance"] = args.tolerance
    if args.merge_gap is not None:
        options["merge_gap"] = args.merge_gap
    result = metrics.deviation_along_target(recovered, target, **options)
    summary = compare_summary(result)
    if args.plot:
        plot_comparison(recovered, target, result, args.plot, title=f"{args.contour} against {args.target}")
    if args.json:
        print(json.dumps(metrics.json_ready(summary), indent=2))
    else:
        print(compare_text(summary))
        if args.plot:
            print(f"figure written to {args.plot}")
    return 0
