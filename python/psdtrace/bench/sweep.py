"""Sweep throughput on a Dask local cluster: runs per second with 1 and with 2 workers, and the
share of the sweep's time that is not spent inside the runs (Dask scheduling, transfer of the
configs and rows, Parquet writes).

The same runs (the paper's sinusoid with the fast PSD, different seeds) are swept once on
a 1-worker and once on a 2-worker cluster; the clusters are started before the clock starts.
``overhead_fraction_N`` = (N x sweep wall time - sum of the runs' own wall times) / sum of the
runs' own wall times: 0 would be a sweep that costs exactly its runs.
"""

from __future__ import annotations

import os
import tempfile
import time

from psdtrace import sweep as sweep_module

BASE = {  # the paper's sinusoid, whole (50 s simulated), fast PSD
    "run": {"psd_mode": "fast", "start_y": 0.10, "end_y": -0.10, "max_duration": 120.0},
    "robot": {"preset": "paper"},
    "contour": {"builtin": "sinusoid"},
}


def _sweep(runs: int) -> sweep_module.Sweep:
    return sweep_module.parse({"base": BASE, "seeds": runs}, source="bench sweep")


def _measure(sweep: sweep_module.Sweep, workers: int, directory: str) -> dict:
    client, cluster = sweep_module.client_for(workers=workers)
    try:
        client.wait_for_workers(workers)
        # warm each worker (imports, first calibration) outside the clock
        client.run(lambda: __import__("psdtrace.simulate"))
        output = os.path.join(directory, f"bench-{workers}.parquet")
        cpu = time.process_time()
        summary = sweep_module.execute(sweep, output, client)
        cpu = time.process_time() - cpu
    finally:
        client.close()
        cluster.close()
    wall, task = summary["wall_seconds"], summary["task_seconds"]
    return {
        "runs_per_s": summary["done"] / wall,
        "wall_s": wall,
        "task_s": task,
        "overhead_fraction": (workers * wall - task) / task,
        "client_cpu_s": cpu,
        "errors": summary["errors"],
    }


def run(quick: bool = False) -> dict:
    runs = 4 if quick else 16
    sweep = _sweep(runs)
    with tempfile.TemporaryDirectory(prefix="psdtrace-bench-sweep-") as directory:
        # one run in this process first: the cost of a run alone, without Dask
        started = time.perf_counter()
        sweep_module.run_one(sweep.config_data(sweep.runs()[0]), sweep.base_dir)
        alone = time.perf_counter() - started
        one = _measure(sweep, 1, directory)
        two = _measure(sweep, 2, directory)
    return {
        "runs": runs,
        "run_alone_s": alone,
        "runs_per_s_1": one["runs_per_s"],
        "runs_per_s_2": two["runs_per_s"],
        "scaling": two["runs_per_s"] / one["runs_per_s"],
        "overhead_fraction_1": one["overhead_fraction"],
        "overhead_fraction_2": two["overhead_fraction"],
        "wall_1_s": one["wall_s"],
        "wall_2_s": two["wall_s"],
        "task_1_s": one["task_s"],
        "task_2_s": two["task_s"],
        "errors": one["errors"] + two["errors"],
        "cpus": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0],
    }
