"""Issue 18's simulator speed goals, for comparing two builds: the loops `psdtrace bench
simulation` and `psdtrace bench plant` time (the paper's sinusoid closed loop with the fast and
the full PSD, interleaved; the plant alone replaying that run's commands with raw frames), each
run from a new loop, best of N by CPU time. Uses only what every build has (`_core.ClosedLoop`,
`_core.Plant.replay`), so it runs with an older build's Python too:

    .venv/bin/python tools/sim_speed.py [N]            # default 5
    /other/checkout/.venv/bin/python tools/sim_speed.py [N]

Run the two builds alternately in the same minute (this VM's CPU speed drifts by up to 1.6x).
Prints {"fast": x, "full": x, "plant": x}: real-time factors (goals: 2000, 200, 300), and
"physics_us_per_tick": the CPU time of the plant's physics alone per control tick (the fast-PSD
plant with no PSD slot ending; 2000x leaves 0.5 us per tick for everything).
"""

from __future__ import annotations

import json
import sys
import time

import numpy as np

from psdtrace import _core, config
from psdtrace.simulate import simulate


def _config(fast: bool):
    return config.from_dict({"run": {"psd_mode": "fast" if fast else "full"}, "contour": {"builtin": "sinusoid"},
                             "robot": {"preset": "paper"}})


def _run(cfg) -> tuple[float, float]:
    loop = _core.ClosedLoop(cfg.plant, cfg.contour(), cfg.follower, cfg.loop)
    cpu = time.process_time()
    while not loop.finished:
        loop.advance(5000)
    return loop.time, time.process_time() - cpu


def main(repetitions: int) -> dict:
    configs = {"full": _config(False), "fast": _config(True)}
    best = {mode: float("inf") for mode in configs}
    simulated = 0.0
    for _ in range(repetitions):
        for mode, cfg in configs.items():
            simulated, cpu = _run(cfg)
            best[mode] = min(best[mode], cpu)
    full = configs["full"]
    commands = np.ascontiguousarray(simulate(configs["fast"])["follower"]["joint_rate_command"])
    start = np.asarray(_core.ClosedLoop(full.plant, full.contour(), full.follower, full.loop).start_position)
    # The plant's physics alone: the fast-PSD plant with the camera's slots made 1 s long, so
    # (almost) none ends: the ten substeps per tick (drives, kinematics, contact, force filter).
    physics = _config(True).plant
    physics.camera.samples_per_slot = int(physics.camera.sample_rate)
    plants = {"plant": full.plant, "physics": physics}
    plant_best = {name: float("inf") for name in plants}
    for _ in range(repetitions):
        for name, options in plants.items():
            plant = _core.Plant(options, full.contour())
            plant.reset_at(start)
            cpu = time.process_time()
            out = plant.replay(commands)
            plant_best[name] = min(plant_best[name], time.process_time() - cpu)
            del out
    ticks = len(commands)
    return {"fast": round(simulated / best["fast"]), "full": round(simulated / best["full"]),
            "plant": round(ticks / full.plant.control_rate / plant_best["plant"]),
            "physics_us_per_tick": round(plant_best["physics"] / ticks * 1e6, 3)}


if __name__ == "__main__":
    print(json.dumps(main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)))
