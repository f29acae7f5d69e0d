"""``psdtrace bench [NAME ...]``: the C++ core against the NumPy/SciPy way, in one run."""

from __future__ import annotations

import argparse


def register(commands) -> None:
    from psdtrace.bench import BENCHMARKS

    bench = commands.add_parser("bench", help="benchmarks: C++ core against the NumPy/SciPy way")
    bench.add_argument("names", nargs="*", metavar="NAME", help=f"one of {', '.join(BENCHMARKS)} (default: all)")
    bench.add_argument("--json", metavar="FILE", help="write (merge) results into this JSON file")
    bench.add_argument("--quick", action="store_true", help="smaller problem sizes, for a smoke run")
    bench.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    from psdtrace import bench

    results = bench.run_benchmarks(args.names, quick=args.quick, log=lambda text: print(text, flush=True))
    if args.json:
        bench.merge_json(args.json, results)
    return 0
