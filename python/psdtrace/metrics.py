"""Metrics of a recovered contour against the true contour, and its signed deviation along a
target contour. The algorithms are in C++ (``metrics`` area); the definitions are documented in
``cpp/include/psdtrace/metrics.hpp`` and the README.

Contours are ``(N, 2)`` arrays of points ``(y, z)`` [m] in path order, N >= 2.
"""

from __future__ import annotations

import math

import numpy as np

from psdtrace import _core
from psdtrace._options import build
from psdtrace._validate import as_rows

#: The metrics of a recovered contour against the truth, in metres (JSON keys).
METRIC_KEYS = ("rms", "max", "hausdorff", "frechet", "mean_offset_y", "mean_offset_z", "corner_overshoot")


def _vector(name: str, values) -> np.ndarray:
    array = np.asarray(values)
    if array.dtype.kind not in "biuf":
        raise TypeError(f"{name} must be a numeric array (got dtype {array.dtype})")
    if array.ndim != 1:
        raise ValueError(f"{name} must have shape (N,) (got {array.shape})")
    return np.ascontiguousarray(array, dtype=np.float64)


def metrics_options(**options) -> "_core.ContourMetricsOptions":
    """A ``ContourMetricsOptions`` with the given fields set over the C++ defaults."""
    return build(_core.ContourMetricsOptions, options, where="metrics")


def target_options(**options) -> "_core.TargetDeviationOptions":
    """A ``TargetDeviationOptions`` with the given fields set over the C++ defaults
    (``material_side`` as ``"below"``, ``"right"`` or ``"left"``)."""
    return build(_core.TargetDeviationOptions, options, where="compare")


def as_dict(metrics: "_core.ContourMetrics") -> dict:
    """The METRIC_KEYS of a ``ContourMetrics`` as floats [m] (``corner_overshoot`` NaN without corners)."""
    return {key: float(getattr(metrics, key)) for key in METRIC_KEYS}


def truth_comparison(truth, **options) -> "_core.TruthComparison":
    """The true contour indexed once, to ``evaluate(recovered)`` several recovered contours."""
    return _core.TruthComparison(as_rows("truth", truth, 2), metrics_options(**options))


def contour_metrics(recovered, truth, **options) -> dict:
    """Every metric of ``recovered`` against ``truth``: a dict with METRIC_KEYS [m].

    Options (C++ ``ContourMetricsOptions``): ``frechet_spacing`` [m], ``hausdorff_densify``,
    ``corner_angle`` [rad], ``corner_window`` [m].
    """
    comparison = truth_comparison(truth, **options)
    return as_dict(comparison.evaluate(as_rows("recovered", recovered, 2)))


def fit_translation(recovered, truth, translate_z: bool = True) -> dict:
    """Best translation of ``recovered`` onto ``truth`` (translation-only ICP, C++): a dict
    ``translation`` (2,) [m] (truth minus recovered), ``rms_after``, ``max_after`` [m] (the
    distances left: shape error and noise), ``iterations``, ``converged``."""
    index = _core.PolylineIndex(as_rows("truth", truth, 2), "truth")
    fit = _core.fit_translation(as_rows("recovered", recovered, 2), index, bool(translate_z))
    return {"translation": np.asarray(fit.translation), "rms_after": float(fit.rms_after),
            "max_after": float(fit.max_after), "iterations": int(fit.iterations), "converged": bool(fit.converged)}


def closest_points(points, curve) -> tuple[np.ndarray, np.ndarray]:
    """Distances ``(N,)`` [m] from ``points`` ``(N, 2)`` to the polyline ``curve`` and the closest points ``(N, 2)``."""
    index = _core.PolylineIndex(as_rows("curve", curve, 2), "curve")
    distance, closest = index.closest_points(as_rows("points", points, 2))
    return np.asarray(distance), np.asarray(closest)


def hausdorff_distance(a, b, densify: float = 0.0) -> float:
    """Symmetric Hausdorff distance [m], vertices to curve (shapely's ``hausdorff_distance``)."""
    return _core.hausdorff_distance(as_rows("a", a, 2), as_rows("b", b, 2), float(densify))


def discrete_frechet_distance(a, b) -> float:
    """Discrete Fréchet distance [m] between the vertex sequences as given (no resampling)."""
    return _core.discrete_frechet_distance(as_rows("a", a, 2), as_rows("b", b, 2))


def frechet_distance(a, b, spacing: float | None = None) -> float:
    """Discrete Fréchet distance [m] after resampling both to ``spacing`` [m]
    (default: ``ContourMetricsOptions.frechet_spacing``)."""
    if spacing is None:
        spacing = _core.ContourMetricsOptions().frechet_spacing
    return _core.frechet_distance(as_rows("a", a, 2), as_rows("b", b, 2), float(spacing))


def find_corners(polyline, corner_angle: float | None = None) -> np.ndarray:
    """Indices of the interior vertices where the direction turns by more than ``corner_angle``
    [rad] (default: ``ContourMetricsOptions.corner_angle``, 60°)."""
    if corner_angle is None:
        corner_angle = _core.ContourMetricsOptions().corner_angle
    return np.asarray(_core.find_corners(as_rows("polyline", polyline, 2), float(corner_angle)), dtype=np.int64)


def _interval_dict(interval) -> dict:
    return {
        "kind": "material_left" if interval.peak > 0 else "removed",
        "start": float(interval.start),
        "end": float(interval.end),
        "peak": float(interval.peak),
        "peak_station": float(interval.peak_station),
    }


def deviation_intervals(station, deviation, tolerance: float, merge_gap: float = 0.0) -> list[dict]:
    """Runs where ``deviation`` [m] exceeds ``+tolerance`` or is below ``-tolerance`` along
    ``station`` [m]: dicts with ``kind``, ``start``, ``end``, ``peak``, ``peak_station``.
    Same-kind runs less than ``merge_gap`` [m] apart are merged."""
    intervals = _core.deviation_intervals(
        _vector("station", station), _vector("deviation", deviation), float(tolerance), float(merge_gap)
    )
    return [_interval_dict(interval) for interval in intervals]


def deviation_along_target(recovered, target, **options) -> dict:
    """Signed normal deviation of ``recovered`` along ``target`` (positive = material left).

    Options (C++ ``TargetDeviationOptions``): ``station_spacing`` [m], ``tolerance`` [m],
    ``max_normal_distance`` [m], ``merge_gap`` [m], ``material_side`` (``"below"``, ``"right"``, ``"left"``).
    Returns ``station`` (N,) [m] along the target, ``point`` (N, 2), ``normal`` (N, 2) towards
    free space, ``deviation`` (N,) [m] (NaN where the normal misses the recovered contour),
    ``intervals`` (see deviation_intervals) and ``tolerance``.
    """
    built = target_options(**options)
    result = _core.deviation_along_target(as_rows("recovered", recovered, 2), as_rows("target", target, 2), built)
    return {
        "station": np.array(result.station),
        "point": np.array(result.point),
        "normal": np.array(result.normal),
        "deviation": np.array(result.deviation),
        "intervals": [_interval_dict(interval) for interval in result.intervals],
        "tolerance": built.tolerance,
        "station_spacing": built.station_spacing,
    }


def json_ready(value):
    """``value`` with NaN floats (recursively in dicts/lists) turned into None, for JSON."""
    if isinstance(value, dict):
        return {key: json_ready(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(item) for item in value]
    if isinstance(value, float) and math.isnan(value):
        return None
    return value
