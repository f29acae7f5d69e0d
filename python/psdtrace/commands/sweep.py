"""``psdtrace sweep SWEEP.toml --output results.parquet [--workers N | --scheduler ADDRESS]``."""

from __future__ import annotations

import argparse
import os
import sys


def register(commands) -> None:
    sweep = commands.add_parser("sweep", help="many simulated runs over a grid of parameters and seeds (Dask, Parquet)")
    sweep.add_argument("sweep", metavar="SWEEP.toml", help="sweep file: base config, seeds, [grid], [random] (docs/sweeps.md)")
    sweep.add_argument("--output", required=True, metavar="RESULTS.parquet",
                       help="results table; a sweep started again with the same output skips finished runs")
    where = sweep.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N",
                       help="local Dask cluster of N worker processes on 127.0.0.1 (default: the number of CPUs)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="an existing Dask scheduler (tcp://host:8786) with its workers, instead of a local cluster")
    sweep.add_argument("--keep-recordings", metavar="DIR",
                       help="save every run's recording (HDF5) into DIR (on the worker's file system)")
    sweep.set_defaults(handler=run)


class _Bar:
    """Runs done, rate and expected remaining time, on one stderr line."""

    def __init__(self, total_runs: int, skipped: int, stream=None):
        self.total, self.skipped, self.stream = total_runs, skipped, stream or sys.stderr
        self._width = 0

    def __call__(self, done: int, todo: int, elapsed: float) -> None:
        width = 30
        fraction = done / max(todo, 1)
        filled = int(round(width * fraction))
        left = f"about {elapsed / done * (todo - done):6.1f} s left" if done else "time left: ? (no run done yet)"
        line = (f"sweep [{'#' * filled}{'.' * (width - filled)}] {done + self.skipped}/{self.total} runs, "
                f"{elapsed:6.1f} s, {left} ")
        self.stream.write("\r" + line.ljust(self._width))  # over the whole previous line
        self._width = len(line)
        self.stream.flush()

    def close(self) -> None:
        self.stream.write("\n")
        self.stream.flush()


def run(args: argparse.Namespace) -> int:
    from psdtrace import sweep as sweep_module

    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1 (got {args.workers})")
    spec = sweep_module.load(args.sweep)
    runs = spec.runs()
    if args.scheduler is None:  # DIR is on the workers' file system: here, when they run here
        sweep_module.check_keep_directory(args.keep_recordings)
    store = sweep_module.ResultStore(args.output, spec, sweep_module.methods())  # checks the output early
    skipped = sum(run.run_id in store.rows for run in runs)
    del store
    print(f"{args.sweep}: {len(runs)} runs ({len(spec.axes)} axes x {len(spec.seeds)} seeds); "
          f"{skipped} already in {args.output}", flush=True)
    client, cluster = sweep_module.client_for(workers=args.workers or os.cpu_count() or 1, scheduler=args.scheduler)
    bar = _Bar(len(runs), skipped)
    try:
        if args.scheduler is not None and not client.scheduler_info().get("workers"):
            print(f"psdtrace: note: the scheduler {args.scheduler} has no workers yet; the runs wait for them "
                  f"(`dask worker {args.scheduler}`)", file=sys.stderr, flush=True)
        summary = sweep_module.execute(spec, args.output, client, keep_recordings=args.keep_recordings, progress=bar)
    finally:
        bar.close()
        client.close()
        if cluster is not None:
            cluster.close()
    if summary["done"]:
        print(f"{summary['done']} runs in {summary['wall_seconds']:.1f} s "
              f"({summary['done'] / summary['wall_seconds']:.2f} runs/s), {summary['errors']} with errors")
    if summary.get("dropped"):
        print(f"{summary['dropped']} rows of runs no longer in {args.sweep} (a value or a seed taken out) "
              f"are not in {args.output} any more")
    print(f"wrote {args.output} ({summary['runs']} rows)")
    return 0
