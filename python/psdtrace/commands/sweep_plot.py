"""``psdtrace sweep-plot results.parquet --x KEY --y METRIC [--hue KEY] --output fig.png``."""

from __future__ import annotations

import argparse


def register(commands) -> None:
    plot = commands.add_parser("sweep-plot", help="a metric of a sweep against one of its axes: median and 5-95 %% band")
    plot.add_argument("results", metavar="RESULTS.parquet", help="results table of psdtrace sweep")
    plot.add_argument("--x", required=True, metavar="KEY", help="axis key on the horizontal axis (as in the sweep file)")
    plot.add_argument("--y", required=True, metavar="METRIC", help="metric column, e.g. fused_rms (metres)")
    plot.add_argument("--hue", metavar="KEY", help="axis key drawn as one line per value")
    plot.add_argument("--output", required=True, metavar="FIG.png", help="figure to write")
    plot.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import sweep_plot

    summary = sweep_plot.plot_file(args.results, args.x, args.y, hue=args.hue, output=args.output)
    print(f"{args.y} against {args.x}: {summary['points']} values from {summary['rows']} runs "
          f"({summary['skipped']} without a value left out); wrote {args.output}")
    return 0
