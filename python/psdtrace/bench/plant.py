"""Plant and closed-loop simulation speed, as real-time factors (simulated seconds per second).

``plant``: the plant alone (1 kHz control, 10 kHz physics, 100 kHz raw PSD electrode samples),
replaying in open loop the joint-rate commands of a closed-loop run of the paper's sinusoid, so
the tool really slides on the contour. ``simulation``: the whole closed loop (plant, PSD chain,
force follower) on the paper's sinusoid, with raw PSD samples ("full") and with the PSD
simulated at the chain's output rate ("fast").

Each loop is run `repetitions` times (5; 2 with --quick), the two PSD modes interleaved so that
both see the same machine, each run from a freshly built loop (its records' first-touch page
faults included, as a user's run has them). The factors are simulated seconds per second of the
BEST run, by wall time (`realtime_factor*`) and by CPU time (`realtime_factor*_cpu`, the steadier
on a shared machine); `*_cpu_median` is the median run's.
"""

from __future__ import annotations

import time

import numpy as np

from psdtrace import _core, config
from psdtrace.simulate import simulate


def _config(fast: bool, duration: float | None):
    run: dict[str, str | float] = {"psd_mode": "fast" if fast else "full"}
    if duration is not None:
        run["max_duration"] = duration
    return config.from_dict({"run": run, "contour": {"builtin": "sinusoid"}, "robot": {"preset": "paper"}})


def _repetitions(quick: bool) -> int:
    return 2 if quick else 5


def _closed_loop(cfg) -> tuple[float, float, float]:
    """(simulated, wall, CPU) seconds of one closed-loop run, from a new loop."""
    loop = _core.ClosedLoop(cfg.plant, cfg.contour(), cfg.follower, cfg.loop)
    start, cpu = time.perf_counter(), time.process_time()
    while not loop.finished:
        loop.advance(5000)
    return loop.time, time.perf_counter() - start, time.process_time() - cpu


def run_plant(quick: bool = False) -> dict:
    duration = 5.0 if quick else None
    cfg = _config(True, duration)
    commands = np.ascontiguousarray(simulate(cfg)["follower"]["joint_rate_command"])
    full = _config(False, duration)
    loop = _core.ClosedLoop(full.plant, full.contour(), full.follower, full.loop)  # for the start pose
    start_position = np.asarray(loop.start_position)
    walls, cpus, frames = [], [], 0
    for _ in range(_repetitions(quick)):
        plant = _core.Plant(full.plant, full.contour())
        plant.reset_at(start_position)
        start, cpu = time.perf_counter(), time.process_time()
        out = plant.replay(commands)
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu)
        frames = int(len(out["psd_raw"]))
        del out
    simulated = len(commands) / full.plant.control_rate
    return {
        "realtime_factor": simulated / min(walls),
        "realtime_factor_cpu": simulated / min(cpus),  # per second of CPU: steadier on a loaded machine
        "realtime_factor_cpu_median": simulated / float(np.median(cpus)),
        "repetitions": len(cpus),
        "simulated_s": simulated,
        "wall_s": min(walls),
        "raw_psd_frames": frames,
    }


def run_simulation(quick: bool = False) -> dict:
    duration = 5.0 if quick else None
    configs = {"full": _config(False, duration), "fast": _config(True, duration)}
    runs: dict[str, list[tuple[float, float, float]]] = {"full": [], "fast": []}
    for _ in range(_repetitions(quick)):
        for mode, cfg in configs.items():  # interleaved: both modes see the same machine
            runs[mode].append(_closed_loop(cfg))
    simulated = runs["full"][0][0]
    best_wall = {mode: min(r[1] for r in runs[mode]) for mode in runs}
    cpus = {mode: [r[2] for r in runs[mode]] for mode in runs}
    return {
        "realtime_factor_full": simulated / best_wall["full"],
        "realtime_factor_fast": runs["fast"][0][0] / best_wall["fast"],
        "realtime_factor_full_cpu": simulated / min(cpus["full"]),
        "realtime_factor_fast_cpu": runs["fast"][0][0] / min(cpus["fast"]),
        "realtime_factor_full_cpu_median": simulated / float(np.median(cpus["full"])),
        "realtime_factor_fast_cpu_median": runs["fast"][0][0] / float(np.median(cpus["fast"])),
        "repetitions": len(cpus["full"]),
        "simulated_s": simulated,
        "wall_full_s": best_wall["full"],
        "wall_fast_s": best_wall["fast"],
    }
