"""``psdtrace compare CONTOUR.csv --target TARGET.csv``: signed deviation along a target.

Structure (kept for hooks such as a report writer): ``register`` adds the options, ``run``
computes ``(recovered, target, result, summary)`` with ``metrics_report.compare_files`` and then
writes each output (figure, JSON or text) from them."""

from __future__ import annotations

import argparse
import json
import math


def register(commands) -> None:
    from psdtrace import _core
    from psdtrace.commands import length_type
    from psdtrace.units import LIMITS

    compare = commands.add_parser("compare", help="signed deviation of a recovered contour along a target")
    compare.add_argument("contour", help="recovered contour CSV (header y,z, metres)")
    compare.add_argument("--target", required=True, help="target contour: CSV (header y,z, metres) or a DXF drawing")
    default_tolerance = _core.TargetDeviationOptions().tolerance
    compare.add_argument("--tolerance", type=length_type("tolerance", LIMITS["tolerance"], allow_zero=False),
                         metavar="L", help=f"allowed |deviation|, e.g. 0.5mm (default {default_tolerance * 1e3:g} mm; "
                                           "a bare number is metres)")
    compare.add_argument("--merge-gap", type=length_type("merge_gap", LIMITS["merge_gap"]), metavar="L",
                         help="merge same-kind intervals closer than this, e.g. 1mm (default 0)")
    compare.add_argument("--probe-radius", type=length_type("probe_radius", LIMITS["probe_radius"]), metavar="R",
                         help="radius of the tool that traced the contour, e.g. 5mm: deviations where it cannot reach "
                              "the target are marked 'not reachable', not material left (default 0)")
    compare.add_argument("--material-side", choices=["below", "above"],
                         help="where the material is relative to the target (default below)")
    compare.add_argument("--plot", metavar="PNG", help="write the comparison figure to this file")
    compare.add_argument("--json", action="store_true", help="print JSON in metres instead of text in mm")
    compare.add_argument("--report", metavar="DIR",
                         help="write the deviation report (figure, interval table, report.json) into DIR")
    compare.add_argument("--exaggerate", type=float, metavar="K",
                         help="report figure: draw the deviation K times larger along the normal (default: automatic)")
    from psdtrace.commands._cad_options import add_cad_arguments

    add_cad_arguments(compare, "the target")
    compare.set_defaults(handler=run)


def options_of(args: argparse.Namespace) -> dict:
    """The ``deviation_along_target`` options given on the command line (lengths in metres)."""
    options = {}
    for name in ("tolerance", "merge_gap", "probe_radius", "material_side"):
        value = getattr(args, name, None)
        if value is not None:
            options[name] = value
    return options


def run(args: argparse.Namespace) -> int:
    from psdtrace import metrics
    from psdtrace.metrics_report import compare_files, compare_text, plot_comparison

    from psdtrace.commands._cad_options import read_contour

    if args.plot is not None:
        from psdtrace import safe_write

        safe_write.check_output(args.plot, (args.contour, args.target), "figure")
    if args.report is not None:  # every report file, before the figure or any report file is written
        from psdtrace import report

        report.check_outputs(args.report, (args.contour, args.target))
    if args.exaggerate is not None and not (math.isfinite(args.exaggerate) and args.exaggerate > 0):
        raise ValueError(f"--exaggerate must be a number > 0 (got {args.exaggerate:g})")
    if args.exaggerate is not None and args.report is None:  # the --plot figure draws the deviation as it is
        raise ValueError("--exaggerate applies to the --report figure; give --report DIR")
    options = options_of(args)
    target_points = read_contour(args.target, args)  # CSV or a DXF drawing (--layer, --chord, --flip)
    recovered, target, result, summary = compare_files(args.contour, args.target, target_points=target_points,
                                                       **options)
    if args.plot is not None:
        plot_comparison(recovered, target, result, args.plot, title=f"{args.contour} against {args.target}")
    if args.report is not None:
        from psdtrace import report

        report.write_report(args.report, recovered, target, result, exaggeration=args.exaggerate,
                            sources={"recovered": args.contour, "target": args.target},
                            inputs=(args.contour, args.target), **options)
    if args.json:
        print(json.dumps(metrics.json_ready(summary), indent=2))
    else:
        print(compare_text(summary))
        if args.plot is not None:
            print(f"figure written to {args.plot}")
        if args.report is not None:
            print(f"report written to {args.report} (deviation.png, intervals.csv, report.json, report.md)")
    return 0
