"""The world and the PSD camera of the simulator: contour queries, contact evaluations and raw PSD
frames from the C++ core, each beside the straightforward vectorised NumPy way, in one run."""

from __future__ import annotations

import time

import numpy as np

from psdtrace import sim


def _best_time(function, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def numpy_closest(points: np.ndarray, queries: np.ndarray, chunk: int = 256) -> np.ndarray:
    """Distance from each query to a polyline, brute force over all segments (chunks of queries)."""
    a, b = points[:-1], points[1:]
    d = b - a
    length2 = np.einsum("ij,ij->i", d, d)
    out = np.empty(len(queries))
    for start in range(0, len(queries), chunk):
        q = queries[start : start + chunk, None, :]  # (C, 1, 2)
        t = np.clip(np.einsum("cij,ij->ci", q - a, d) / length2, 0.0, 1.0)
        foot = a + t[..., None] * d
        out[start : start + chunk] = np.sqrt(((q - foot) ** 2).sum(axis=2)).min(axis=1)
    return out


def numpy_camera_frames(camera, position, samples: int, seed: int = 1) -> np.ndarray:
    """The camera's per-sample model (modulated LED, rectified flicker, shot + amplifier noise,
    ADC) as whole-array NumPy, for one steady LED; the electrode split comes from the camera."""
    o = camera.options
    spot = camera.spot(position)
    split = np.asarray(camera.electrode_currents(o.ambient_centroid_u, o.ambient_centroid_v, 1.0))
    n = np.arange(samples)
    cycles = o.modulation_frequency * (n % o.samples_per_slot) / o.sample_rate + o.modulation_phase / (2 * np.pi)
    on = np.mod(cycles + 0.25, 1.0) < 0.5
    t = o.start_time + n / o.sample_rate
    shape = 0.5 * np.pi * np.abs(np.sin(np.pi * o.ambient_flicker_frequency * t + o.ambient_flicker_phase)) - 1.0
    ambient = o.ambient_current * (1.0 + o.ambient_flicker_depth * shape)
    mean = o.dark_current + ambient[:, None] * split + on[:, None] * np.asarray(spot.currents)
    variance = 1.602176634e-19 * o.sample_rate * mean + o.current_noise_density**2 * 0.5 * o.sample_rate
    rng = np.random.default_rng(seed)
    current = mean + np.sqrt(variance) * rng.standard_normal(mean.shape)
    counts_per_ampere = o.transimpedance_gain * 2 ** (o.adc_bits - 1) / o.adc_full_scale
    codes = np.clip(np.rint(current * counts_per_ampere), -(2 ** (o.adc_bits - 1)), 2 ** (o.adc_bits - 1) - 1)
    return codes.astype(np.int16)


def run(quick: bool = False) -> dict:
    rng = np.random.default_rng(3)
    contour = sim.contour("sinusoid")
    points = contour.points
    count = 20_000 if quick else 200_000
    y = rng.uniform(-0.1, 0.1, count)
    queries = np.column_stack([y, 0.02 * np.sin(2 * np.pi * y / (0.2 / 1.5)) + rng.uniform(0.0, 0.01, count)])
    distances = contour.query(queries)[3]
    if not np.allclose(np.abs(distances[:2000]), numpy_closest(points, queries[:2000]), atol=1e-12):
        raise RuntimeError("world bench: C++ and NumPy distances disagree")
    cpp_query_s = _best_time(lambda: contour.query(queries), 5)
    numpy_subset = queries[: count // 10]
    numpy_query_s = _best_time(lambda: numpy_closest(points, numpy_subset), 2) * 10

    model = sim.contact_model(contour)
    velocities = np.tile([-0.01, 0.0], (count, 1))
    contact_s = _best_time(lambda: model.evaluate_batch(queries, velocities), 5)

    camera = sim.psd_camera("paper")
    positions, axes = sim.led_arrays([[0.03, 0.01]])
    samples = 1_000_000 if quick else 10_000_000
    frames = camera.generate(positions, axes, 0, samples)
    baseline = numpy_camera_frames(camera, [0.03, 0.01], min(samples, 1_000_000))
    if np.abs(frames[: len(baseline)].mean(axis=0) - baseline.mean(axis=0)).max() > 0.5:
        raise RuntimeError("world bench: C++ and NumPy camera means disagree")
    camera_s = _best_time(lambda: camera.generate(positions, axes, 0, samples), 3)
    numpy_camera_s = _best_time(lambda: numpy_camera_frames(camera, [0.03, 0.01], len(baseline)), 2) * samples / len(baseline)
    return {
        "contour_queries_per_s": count / cpp_query_s,
        "numpy_contour_queries_per_s": count / numpy_query_s,
        "contour_ratio": numpy_query_s / cpp_query_s,
        "contact_evaluations_per_s": count / contact_s,
        "contact_realtime_factor_at_10kHz": count / contact_s / 1e4,
        "camera_frames_per_s": samples / camera_s,
        "numpy_camera_frames_per_s": samples / numpy_camera_s,
        "camera_ratio": numpy_camera_s / camera_s,
        "camera_realtime_factor_at_100kSps": samples / camera_s / camera.options.sample_rate,
    }
