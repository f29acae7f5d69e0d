"""``psdtrace bench fusion``: the whole C++ fusion (backlash identification + RTS blend) per
sample at 10^4, 10^5 and 10^6 ticks (one PSD sample per tick), on synthetic paper-like data;
the online estimator per control tick (``online_us_per_tick``: tick + one PSD update + the
estimate, over 10^6 ticks); and the blend's filter + RTS smoother against the same filter and
smoother written with filterpy (``KalmanFilter.batch_filter`` + ``rts_smoother``, the same
model, noise levels and prior; ``filterpy_us_per_sample``, ``ratio_filterpy``, and the largest
difference of the two smoothed series as a check that they compute the same thing).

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


def _best(function, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def online(n: int, repeats: int = 3) -> dict:
    """The online estimator over n ticks with one PSD sample each (the controller's per-tick work)."""
    arm, t, encoder, quantum, led = synthetic(n)
    options = _core.OnlineEstimatorOptions()
    options.deadband_plus, options.deadband_minus = [0.05, 0.01], [-0.06, -0.008]
    options.encoder_quantum = [float(quantum[0]), float(quantum[1])]
    arm_options = _core.PanTiltArmOptions()
    arm_options.link_length = 0.35
    arm_options.plane_x = 0.35
    intensity = np.ones(n)
    valid = np.ones(n, dtype=np.uint8)
    slots = np.zeros(0, dtype=np.int32)
    track = None

    def once():
        nonlocal track
        track = _core.run_online_estimator(arm_options, options, t, encoder, t, led, intensity, valid, slots)

    seconds = _best(once, repeats)
    cpu = time.process_time()
    once()
    cpu = time.process_time() - cpu
    assert track is not None
    # The batch call loops in C++ (tick + update + estimate + storing the outputs): its time per
    # tick is what the controller spends on the estimator. cpu_us_per_tick: one more run timed on
    # the process's CPU clock (less inflated than wall time on a loaded machine).
    return {"us_per_tick": 1e6 * seconds / n, "cpu_us_per_tick": 1e6 * cpu / n, "ticks": n,
            "accepted": int(track.accepted)}


def smoother_series(n: int, seed: int = 2):
    """A residual like the blend's: a random walk (1e-4 m/sqrt(s)) seen in white noise whose
    variance varies sample to sample, at 1 kHz."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 1e-3
    rate = 1e-8  # [m^2/s]
    walk = np.cumsum(rng.normal(0.0, math.sqrt(rate * 1e-3), n))
    variance = (5e-4 * rng.uniform(0.5, 1.5, n)) ** 2
    return t, walk + rng.normal(0.0, np.sqrt(variance)), variance, rate


def filterpy_smooth(t, values, variance, rate):
    """The same scalar random-walk filter + RTS smoother with filterpy (best use of its API:
    batch_filter with per-step F, Q, H, R, then rts_smoother)."""
    from filterpy.kalman import KalmanFilter

    n = len(values)
    kf = KalmanFilter(dim_x=1, dim_z=1)
    kf.x = np.array([[values[0]]])
    kf.P = np.array([[100.0 * variance[0]]])
    dt = np.diff(t, prepend=t[0])
    Fs = np.ones((n, 1, 1))
    Qs = (rate * dt).reshape(n, 1, 1)
    Hs = np.ones((n, 1, 1))
    Rs = variance.reshape(n, 1, 1)
    means, covariances, _, _ = kf.batch_filter(values.reshape(n, 1, 1), Fs=Fs, Qs=Qs, Hs=Hs, Rs=Rs)
    smoothed, _, _, _ = kf.rts_smoother(means, covariances, Fs=Fs, Qs=Qs)
    return smoothed[:, 0, 0]


def smoother(n: int, repeats: int = 3) -> dict:
    t, values, variance, rate = smoother_series(n)
    result = {}

    def cpp():
        result["cpp"] = np.asarray(_core.smooth_random_walk(t, values, variance, rate))

    def baseline():
        result["filterpy"] = filterpy_smooth(t, values, variance, rate)

    cpp_seconds = _best(cpp, repeats)
    filterpy_seconds = _best(baseline, repeats)
    return {"samples": n, "cpp_us_per_sample": 1e6 * cpp_seconds / n,
            "filterpy_us_per_sample": 1e6 * filterpy_seconds / n,
            "max_abs_difference": float(np.max(np.abs(result["cpp"] - result["filterpy"])))}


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
    online_result = online(100_000 if quick else 1_000_000)
    smoother_result = smoother(5_000 if quick else 100_000)
    return {
        "online_us_per_tick": online_result["us_per_tick"],
        "online": online_result,
        "smoother_us_per_sample": smoother_result["cpp_us_per_sample"],
        "filterpy_us_per_sample": smoother_result["filterpy_us_per_sample"],
        "ratio_filterpy": smoother_result["filterpy_us_per_sample"] / smoother_result["cpp_us_per_sample"],
        "filterpy_max_abs_difference": smoother_result["max_abs_difference"],
        "us_per_sample": per_sample,
        "python_one_model_evaluation_us_per_sample": python_us,
        "ratio_python_one_evaluation_to_cpp_whole_fusion": python_us / largest,
        "identified": identified,
        "true": {"pan": [0.05, -0.06], "tilt": [0.01, -0.008]},
    }
