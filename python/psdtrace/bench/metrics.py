"""Metrics benchmark: the C++ grid index and Fréchet wavefront against the NumPy way.

- closest points: 10^5 recovered points against a 10^4-segment truth; the baseline is shapely's
  ``STRtree`` of the truth's segments (``query_nearest`` with the exact point-to-segment
  distance, vectorised over all points: the best an indexed Python library does), on all points.
- discrete Fréchet: 2000 x 2000 points; NumPy baseline is the anti-diagonal recurrence
  vectorised over each diagonal (the fastest plain-NumPy form).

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

    return {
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
