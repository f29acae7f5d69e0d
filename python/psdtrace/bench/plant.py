"""Plant and closed-loop simulation speed, as real-time factors (simulated seconds per second).

``plant``: the plant alone (1 kHz control, 10 kHz physics, 100 kHz raw PSD electrode samples),
replaying in open loop the joint-rate commands of a closed-loop run of the paper's sinusoid, so
the tool really slides on the contour. ``simulation``: the whole closed loop (plant, PSD chain,
force follower) on the paper's sinusoid, with raw PSD samples ("full") and with the PSD
simulated at the chain's output rate ("fast").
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


def _closed_loop(fast: bool, duration: float | None) -> tuple[float, float, float]:
    """(simulated, wall, CPU) seconds of one closed-loop run."""
    cfg = _config(fast, duration)
    loop = _core.ClosedLoop(cfg.plant, cfg.contour(), cfg.follower, cfg.loop)
    start, cpu = time.perf_counter(), time.process_time()
    while not loop.finished:
        loop.advance(5000)
    return loop.time, time.perf_counter() - start, time.process_time() - cpu


def run_plant(quick: bool = False) -> dict:
    duration = 5.0 if quick else None
    cfg = _config(True, duration)
    commands = simulate(cfg)["follower"]["joint_rate_command"]
    full = _config(False, duration)
    plant = _core.Plant(full.plant, full.contour())
    loop = _core.ClosedLoop(full.plant, full.contour(), full.follower, full.loop)  # for the start pose
    plant.reset_at(np.asarray(loop.start_position))
    start, cpu = time.perf_counter(), time.process_time()
    out = plant.replay(np.ascontiguousarray(commands))
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    simulated = len(commands) / full.plant.control_rate
    return {
        "realtime_factor": simulated / wall,
        "realtime_factor_cpu": simulated / cpu,  # per second of CPU: steadier on a loaded machine
        "simulated_s": simulated,
        "wall_s": wall,
        "raw_psd_frames": int(len(out["psd_raw"])),
    }


def run_simulation(quick: bool = False) -> dict:
    duration = 5.0 if quick else None
    full_sim, full_wall, full_cpu = _closed_loop(False, duration)
    fast_sim, fast_wall, fast_cpu = _closed_loop(True, duration)
    return {
        "realtime_factor_full": full_sim / full_wall,
        "realtime_factor_fast": fast_sim / fast_wall,
        "realtime_factor_full_cpu": full_sim / full_cpu,
        "realtime_factor_fast_cpu": fast_sim / fast_cpu,
        "simulated_s": full_sim,
        "wall_full_s": full_wall,
        "wall_fast_s": fast_wall,
    }
