"""``psdtrace metrics CONTOUR.csv --truth TRUTH.csv``: a recovered contour against the true one."""

from __future__ import annotations

import argparse
import json


def register(commands) -> None:
    metrics = commands.add_parser("metrics", help="metrics of a recovered contour against the true one")
    metrics.add_argument("contour", help="recovered contour CSV (header y,z, metres)")
    metrics.add_argument("--truth", required=True, help="true contour CSV (header y,z, metres)")
    metrics.add_argument("--json", action="store_true", help="print JSON in metres instead of a table in mm")
    metrics.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import metrics
    from psdtrace.contour_io import read_contour_csv
    from psdtrace.metrics_report import metrics_table

    recovered = read_contour_csv(args.contour)
    truth = read_contour_csv(args.truth)
    values = metrics.contour_metrics(recovered, truth)
    if args.json:
        print(json.dumps(metrics.json_ready(values), indent=2))
    else:
        print(f"{args.contour} against {args.truth} ({len(recovered)} points, truth {len(truth)} points)")
        print(metrics_table(values))
    return 0
