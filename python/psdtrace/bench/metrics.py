"""Metrics benchmark: the C++ grid index and Fréchet wavefront against the NumPy way.

- closest points: 10^5 recovered points against a 10^4-segment truth; the baseline is shapely's
  ``STRtree`` of the truth's segments (``query_nearest`` with the exact point-to-segment
  distance, vectorised over all points: the best an indexed Python library does), on all points.
- discrete Fréchet: 2000 x 2000 points of two random walks (far apart: the whole table); NumPy
  baseline is the anti-diagonal recurrence vectorised over each diagonal (the fastest
  plain-NumPy form).
- discrete Fréchet of close curves (``discrete_frechet_close``): a 5 x 10^4-point noisy path
  against the 1300-point curve it follows (a recovered contour against its truth at the metric's
  0.2 mm); the C++ search evaluates only the band of the table near its diagonal, the NumPy
  baseline the whole table as above.

Both sides run the same inputs the same number of times (best of ``repeats``).
"""

from __future__ import annotations

import time

import numpy as np

from psdtrace import metrics


def _best_time(function, repeats: int) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def _shapely_closest(points, curve):
    """Distance of every point to the polyline through an STRtree of its segments (the tree is
    built inside, as the C++ index is)."""
    import shapely

    segments = shapely.linestrings(np.stack([curve[:-1], curve[1:]], axis=1))
    tree = shapely.STRtree(segments)
    _, distance = tree.query_nearest(shapely.points(points), return_distance=True, all_matches=False)
    return distance


def _numpy_frechet(a, b):
    n, m = len(a), len(b)
    inf = np.inf
    previous = np.full(m + 1, inf)
    before = np.full(m + 1, inf)
    current = np.full(m + 1, inf)
    current[1] = np.sum((a[0] - b[0]) ** 2)
    for k in range(1, n + m - 1):
        before, previous, current = previous, current, before
        first, last = max(0, k - n + 1), min(k, m - 1)
        j = np.arange(first, last + 1)
        d2 = np.sum((a[k - j] - b[j]) ** 2, axis=1)
        reach = np.minimum(np.minimum(previous[j + 1], previous[j]), before[j])
        current[j + 1] = np.maximum(d2, reach)
        if last + 1 <= m - 1:
            current[last + 2] = inf
    return float(np.sqrt(current[m]))


def run(quick: bool) -> dict:
    rng = np.random.default_rng(2024)
    points_count, segments = (10_000, 1_000) if quick else (100_000, 10_000)
    y = np.linspace(-0.1, 0.1, segments + 1)
    truth = np.column_stack([y, 0.01 * np.sin(2 * np.pi * y / 0.08)])
    ys = rng.uniform(-0.1, 0.1, points_count)
    recovered = np.column_stack([ys, 0.01 * np.sin(2 * np.pi * ys / 0.08)]) + rng.normal(0, 1e-3, (points_count, 2))

    repeats = 2 if quick else 3
    cpp_closest = _best_time(lambda: metrics.closest_points(recovered, truth), repeats)
    shapely_closest = _best_time(lambda: _shapely_closest(recovered, truth), repeats)
    got, _ = metrics.closest_points(recovered, truth)
    closest_agree = bool(np.allclose(got, _shapely_closest(recovered, truth), rtol=1e-9, atol=1e-15))

    length = 300 if quick else 2000
    a = np.cumsum(rng.normal(0, 1e-3, (length, 2)), axis=0)
    b = np.cumsum(rng.normal(0, 1e-3, (length, 2)), axis=0)
    cpp_frechet = _best_time(lambda: metrics.discrete_frechet_distance(a, b), repeats)
    numpy_frechet = _best_time(lambda: _numpy_frechet(a, b), repeats)
    reference = _numpy_frechet(a, b)
    frechet_agree = bool(abs(reference - metrics.discrete_frechet_distance(a, b)) <= 1e-15)

    # A recovered contour against its truth: a long noisy path along a curve, the truth sampled
    # at 0.2 mm as the metric resamples it. The C++ search evaluates the band of the table near
    # its diagonal; the NumPy baseline is the whole table by anti-diagonals.
    path_count, truth_count = (5_000, 300) if quick else (50_000, 1_300)
    s = np.linspace(0.0, 1.0, path_count)
    path = np.column_stack([0.26 * s, 0.01 * np.sin(25 * s)]) + rng.normal(0, 5e-4, (path_count, 2))
    t = np.linspace(0.0, 1.0, truth_count)
    curve = np.column_stack([0.26 * t, 0.01 * np.sin(25 * t)])
    cpp_close = _best_time(lambda: metrics.discrete_frechet_distance(path, curve), repeats)
    numpy_close = _best_time(lambda: _numpy_frechet(path, curve), repeats)
    close_reference = _numpy_frechet(path, curve)
    close_agree = bool(abs(close_reference - metrics.discrete_frechet_distance(path, curve)) <= 1e-15)

    return {
        "discrete_frechet_close": {
            "n": path_count,
            "m": truth_count,
            "repeats": repeats,
            "cpp_seconds": cpp_close,
            "cpp_ns_per_table_cell": cpp_close / (path_count * truth_count) * 1e9,
            "numpy_table_seconds": numpy_close,
            "speedup": numpy_close / cpp_close,
            "agree": close_agree,
        },
        "closest_points": {
            "points": points_count,
            "segments": segments,
            "repeats": repeats,
            "cpp_seconds": cpp_closest,
            "shapely_strtree_seconds": shapely_closest,
            "speedup": shapely_closest / cpp_closest,
            "agree": closest_agree,
        },
        "discrete_frechet": {
            "n": length,
            "m": length,
            "cpp_seconds": cpp_frechet,
            "cpp_ns_per_cell": cpp_frechet / (length * length) * 1e9,
            "repeats": repeats,
            "numpy_seconds": numpy_frechet,
            "speedup": numpy_frechet / cpp_frechet,
            "agree": frechet_agree,
        },
    }
