"""``psdtrace bench fusion``: the whole C++ fusion (backlash identification + RTS blend) per
sample at 10^4, 10^5 and 10^6 ticks (one PSD sample per tick), on synthetic paper-like data.

Baseline beside it: one evaluation of the same backlash model (two play operators + the arm's
forward map) written as a plain Python/NumPy loop; a Python identification needs tens of such
evaluations, the C++ fusion does all of its work in the time shown.
"""

from __future__ import annotations

import math
import time

import numpy as np

from psdtrace import _core


def synthetic(n: int, seed: int = 1):
    """Ticks at 1 kHz, encoder paths with reversals, joints through known backlash, PSD = LED + noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(1, n + 1) * 1e-3
    seconds = t[-1]
    motor = np.column_stack([0.25 * np.sin(2 * math.pi * 0.11 * t) - 0.04 * t / seconds,
                             0.09 * np.sin(2 * math.pi * 0.37 * t + 0.5)])
    quantum = 2 * math.pi / (512 * 66)
    encoder = np.floor(motor / quantum) * quantum
    joints = np.empty_like(motor)
    for j, (plus, minus) in enumerate(((0.05, -0.06), (0.01, -0.008))):
        options = _core.BacklashOptions()
        options.deadband_plus, options.deadband_minus = plus, minus
        joints[:, j] = _core.Backlash(options).apply(np.ascontiguousarray(motor[:, j]))
    arm_options = _core.PanTiltArmOptions()
    arm_options.link_length = 0.35
    arm_options.plane_x = 0.35
    arm = _core.PanTiltArm(arm_options)
    angle = np.asarray(arm.tool_angle(joints))
    turned = 0.012 * np.column_stack([-np.sin(angle), np.cos(angle)])  # LED offset (0, 12 mm) in the tool frame
    led = np.asarray(arm.forward(joints)) + turned + rng.normal(0.0, 5e-4, (n, 2))
    return arm, t, np.ascontiguousarray(encoder), np.array([quantum, quantum]), np.ascontiguousarray(led)


def _python_model(encoder, link_length):
    out = np.empty_like(encoder)
    y0 = y1 = 0.0
    for k, (e0, e1) in enumerate(encoder.tolist()):
        y0 = min(max(y0, e0 - 0.05), e0 + 0.06)
        y1 = min(max(y1, e1 - 0.01), e1 + 0.008)
        out[k, 0] = link_length * math.cos(y1) * math.sin(y0)
        out[k, 1] = link_length * math.sin(y1)
    return out


def run(quick: bool) -> dict:
    sizes = [10_000, 30_000] if quick else [10_000, 100_000, 1_000_000]
    per_sample = {}
    identified = {}
    for n in sizes:
        arm, t, encoder, quantum, led = synthetic(n)
        fusion = _core.Fusion(arm, _core.FusionOptions())
        weight = np.ones(n)
        best = float("inf")
        for _ in range(1 if n >= 1_000_000 else 3):
            start = time.perf_counter()
            result = fusion.run(t, encoder, quantum, t, led, weight)
            best = min(best, time.perf_counter() - start)
        per_sample[str(n)] = 1e6 * best / n
        identified[str(n)] = {"pan": [result.backlash[0].deadband_plus, result.backlash[0].deadband_minus],
                              "tilt": [result.backlash[1].deadband_plus, result.backlash[1].deadband_minus],
                              "iterations": result.iterations}
    python_n = min(sizes[-1], 100_000)
    _, _, encoder, _, _ = synthetic(python_n)
    start = time.perf_counter()
    _python_model(encoder, 0.35)
    python_us = 1e6 * (time.perf_counter() - start) / python_n
    largest = per_sample[str(sizes[-1])]
    return {
        "us_per_sample": per_sample,
        "python_one_model_evaluation_us_per_sample": python_us,
        "ratio_python_one_evaluation_to_cpp_whole_fusion": python_us / largest,
        "identified": identified,
        "true": {"pan": [0.05, -0.06], "tilt": [0.01, -0.008]},
    }
