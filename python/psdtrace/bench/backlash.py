"""``psdtrace bench backlash``: the C++ play operator (paper eq. 1) and the C++ joint drive
against the same play operator as a numba-compiled loop (a play operator has a state, so NumPy
cannot vectorise it; a compiled loop is the best a Python baseline does). Both sides run the same
input the same number of times (best of ``REPEATS``), the numba function compiled before timing."""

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


REPEATS = 5


def _play_operator(inputs, deadband_plus, deadband_minus):
    outputs = np.empty_like(inputs)
    y = 0.0
    for k in range(inputs.shape[0]):
        y = min(max(y, inputs[k] - deadband_plus), inputs[k] - deadband_minus)
        outputs[k] = y
    return outputs


def _numba_play_operator():
    import numba

    return numba.njit(cache=False, fastmath=False)(_play_operator)


def run(quick: bool) -> dict:
    import psdtrace

    n = 20_000 if quick else 1_000_000
    inputs = np.cumsum(np.random.default_rng(1).normal(0.0, 1e-3, n))
    backlash = psdtrace.Backlash(deadband_plus=0.004, deadband_minus=-0.004)
    cpp = _best_time(lambda: backlash.apply(inputs), REPEATS)
    compiled = _numba_play_operator()
    reference = compiled(inputs, 0.004, -0.004)  # compiles before timing
    baseline = _best_time(lambda: compiled(inputs, 0.004, -0.004), REPEATS)
    drive = psdtrace.Drive(deadband_plus=0.004, deadband_minus=-0.004)
    commands = np.sin(np.linspace(0.0, 50.0, n))
    drive_time = _best_time(lambda: drive.run(commands, 1e-4), 3)
    return {
        "samples": n,
        "repeats": REPEATS,
        "cpp_samples_per_s": n / cpp,
        "numba_samples_per_s": n / baseline,
        "speedup": baseline / cpp,
        "agree": bool(np.array_equal(
            reference, np.asarray(psdtrace.Backlash(deadband_plus=0.004, deadband_minus=-0.004).apply(inputs)))),
        "drive_steps_per_s": n / drive_time,
    }
