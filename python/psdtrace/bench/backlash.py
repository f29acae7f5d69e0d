"""``psdtrace bench backlash``: the C++ play operator (paper eq. 1) and the C++ joint drive
against the same models written as plain Python/NumPy loops (a play operator has a state, so
NumPy cannot vectorise it)."""

from __future__ import annotations

import time

import numpy as np


def _best_time(function, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def _python_play_operator(inputs, deadband_plus, deadband_minus):
    outputs = np.empty_like(inputs)
    y = 0.0
    for k, u in enumerate(inputs.tolist()):
        y = min(max(y, u - deadband_plus), u - deadband_minus)
        outputs[k] = y
    return outputs


def run(quick: bool) -> dict:
    import psdtrace

    n = 20_000 if quick else 1_000_000
    inputs = np.cumsum(np.random.default_rng(1).normal(0.0, 1e-3, n))
    backlash = psdtrace.Backlash(deadband_plus=0.004, deadband_minus=-0.004)
    cpp = _best_time(lambda: backlash.apply(inputs), 5)
    python_n = min(n, 200_000)
    python = _best_time(lambda: _python_play_operator(inputs[:python_n], 0.004, -0.004), 1) * n / python_n
    drive = psdtrace.Drive(deadband_plus=0.004, deadband_minus=-0.004)
    commands = np.sin(np.linspace(0.0, 50.0, n))
    drive_time = _best_time(lambda: drive.run(commands, 1e-4), 3)
    return {
        "samples": n,
        "cpp_samples_per_s": n / cpp,
        "python_samples_per_s": n / python,
        "speedup": python / cpp,
        "drive_steps_per_s": n / drive_time,
    }
