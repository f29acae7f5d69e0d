"""``psdtrace bench``: each benchmark runs the C++ core and the NumPy/SciPy baseline side by side
in one process and returns the dict stored under its own key of the JSON report."""

from __future__ import annotations

import json
import os
from typing import Callable, Dict

from psdtrace.bench import metrics as metrics_bench
from psdtrace.bench import plant as plant_bench
from psdtrace.bench import psd_chain
from psdtrace.bench import backlash
from psdtrace.bench import sim_world
from psdtrace.bench import serial
from psdtrace.bench import calibration
from psdtrace.bench import fusion
from psdtrace.bench import device


def _sweep_run(quick: bool) -> dict:
    from psdtrace.bench import sweep  # needs dask[distributed] and pyarrow

    return sweep.run(quick)


# name on the command line -> (JSON key, function(quick) -> dict)
BENCHMARKS: Dict[str, tuple[str, Callable[[bool], dict]]] = {
    "psd": ("psd_chain", psd_chain.run),
    "backlash": ("backlash", backlash.run),
    "metrics": ("metrics", metrics_bench.run),
    "plant": ("plant", plant_bench.run_plant),
    "simulation": ("simulation", plant_bench.run_simulation),
    "world": ("sim_world", sim_world.run),
    "serial": ("serial", serial.run),
    "calibration": ("calibration", calibration.run),
    "fusion": ("fusion", fusion.run),
    "sweep": ("sweep", _sweep_run),
    "device": ("device", device.run),
}


def run_benchmarks(names=None, *, quick: bool = False, log=print) -> dict:
    """Run the named benchmarks (default: all); returns {JSON key: results}."""
    names = list(names or BENCHMARKS)
    unknown = [name for name in names if name not in BENCHMARKS]
    if unknown:
        raise ValueError(f"unknown benchmark {unknown[0]!r}; choose from {', '.join(BENCHMARKS)}")
    results = {}
    for name in names:
        key, function = BENCHMARKS[name]
        log(f"[bench] {name} ...")
        results[key] = function(quick)
        log(f"[bench] {name}: {json.dumps(results[key])}")
    return results


def merge_json(path: str, results: dict) -> None:
    """Merge ``results`` into the JSON report at ``path`` (created if absent)."""
    merged = {}
    if os.path.exists(path):
        with open(path, encoding="utf-8") as handle:
            merged = json.load(handle)
    merged.update(results)
    from psdtrace import safe_write

    safe_write.write_json(path, merged, allow_nan=True)
