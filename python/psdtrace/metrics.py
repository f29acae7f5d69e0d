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


#: material sides a contour can have (the free space is the other side): the C++ enum's names
MATERIAL_SIDES = tuple(_core.MaterialSide.__members__)


def metrics_options(**options) -> _core.ContourMetricsOptions:
    """A ``ContourMetricsOptions`` with the given fields set over the C++ defaults.

    Units as the C++ struct (``corner_angle`` in radians here); :func:`contour_metrics` takes
    ``corner_angle`` in degrees like the CLI; ``material_side`` by name, ``"below"``)."""
    return build(_core.ContourMetricsOptions, options, where="metrics")


def target_options(**options) -> _core.TargetDeviationOptions:
    """A ``TargetDeviationOptions`` with the given fields set over the C++ defaults
    (``material_side`` by name: ``"below"``, ``"above"``, ``"right"`` or ``"left"``)."""
    return build(_core.TargetDeviationOptions, options, where="compare")


def as_dict(metrics: _core.ContourMetrics) -> dict:
    """The METRIC_KEYS of a ``ContourMetrics`` as floats [m] (``corner_overshoot`` NaN without corners)."""
    return {key: float(getattr(metrics, key)) for key in METRIC_KEYS}


def stretch_dict(stretch) -> dict:
    """An ``UnreachableStretch`` as a dict [m]: ``start``, ``end``, ``length`` (arc length along
    the contour), ``start_point``, ``end_point`` ([y, z]), ``depth``."""
    return {"start": float(stretch.start), "end": float(stretch.end), "length": float(stretch.length),
            "start_point": [float(stretch.start_y), float(stretch.start_z)],
            "end_point": [float(stretch.end_y), float(stretch.end_z)], "depth": float(stretch.depth)}


def detail_dict(result: _core.ContourMetrics) -> dict:
    """What a ``ContourMetrics`` says beyond METRIC_KEYS: whether the recovered contour was
    reversed for Fréchet, the compared span of the truth, its corners, the unreachable stretches."""
    return {
        "reversed": bool(result.reversed),
        "span": {"start": float(result.span_start), "end": float(result.span_end)},
        "truth_length": float(result.truth_length),
        "point_count": int(result.point_count),
        "corners": [[float(y), float(z)] for y, z in np.asarray(result.corner_point).reshape(-1, 2)],
        "unreachable": [stretch_dict(stretch) for stretch in result.unreachable],
    }


def _comparison_options(corner_angle, options: dict) -> dict:
    if corner_angle is not None:
        angle = float(corner_angle)
        if not (math.isfinite(angle) and 0.0 < angle < 180.0):
            raise ValueError(f"corner_angle must be in (0, 180) degrees (got {corner_angle!r})")
        options["corner_angle"] = math.radians(angle)
    return options


def truth_comparison(truth, traced=None, margin: float = 0.0, corner_angle: float | None = None,
                     **options) -> _core.TruthComparison:
    """The true contour prepared once (probe-reachable, cut to the span ``traced`` covers) to
    ``evaluate(recovered)`` several recovered contours. Options as :func:`contour_metrics`."""
    built = metrics_options(**_comparison_options(corner_angle, options))
    truth_rows = as_rows("truth", truth, 2)
    if traced is None:
        return _core.TruthComparison(truth_rows, built)
    return _core.TruthComparison(truth_rows, built, as_rows("traced", traced, 2), float(margin))


def contour_metrics(recovered, truth, traced=None, margin: float = 0.0, corner_angle: float | None = None,
                    detail: bool = False, **options) -> dict:
    """Every metric of ``recovered`` against ``truth``: a dict with METRIC_KEYS [m].

    ``traced``: points of what the tool traced ((K, 2) [m], e.g. a run's true contact points):
    every metric is then over the span of the truth they cover (widened by ``margin`` [m]);
    without it, over the whole truth. ``corner_angle`` [degrees] (default 60, as ``psdtrace
    metrics --corner-angle``): a truth vertex turning by more than this is a corner. Other options
    (C++ ``ContourMetricsOptions``): ``probe_radius`` [m] (compare with the truth as a disc of this
    radius can touch it, see ``probe_reachable``; 0 = the sharp truth), ``material_side``
    (``"below"``, ``"above"``, ...), ``frechet_spacing`` [m], ``hausdorff_densify``,
    ``corner_window`` [m], ``probe_min_depth`` [m], ``orient_frechet``. The Fréchet distance
    compares both curves in the same direction. ``detail=True`` adds :func:`detail_dict`'s keys.
    """
    comparison = truth_comparison(truth, traced=traced, margin=margin, corner_angle=corner_angle, **options)
    result = comparison.evaluate(as_rows("recovered", recovered, 2))
    values = as_dict(result)
    if detail:
        values.update(detail_dict(result))
    return values


def probe_reachable(contour, probe_radius: float, material_side: str = "below", min_depth: float | None = None) -> dict:
    """The contour as a disc probe of radius ``probe_radius`` [m] can touch it (C++
    ``probe_reachable``: the free space opened by the disc; concave corners sharper than the
    radius become fillets). Returns ``curve`` (M, 2) [m] and ``unreachable``: a list of
    :func:`stretch_dict` (stretches shallower than ``min_depth`` [m], default 1 µm, not listed)."""
    values: dict = {"material_side": material_side}
    if min_depth is not None:
        values["min_depth"] = min_depth
    options = build(_core.ProbeReachOptions, values, where="probe_reachable")
    reach = _core.probe_reachable(as_rows("contour", contour, 2), float(probe_radius), options)
    return {"curve": np.asarray(reach.curve), "unreachable": [stretch_dict(s) for s in reach.unreachable],
            "probe_radius": float(reach.probe_radius)}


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
    [degrees] (default 60, as ``psdtrace metrics --corner-angle``)."""
    angle = _core.ContourMetricsOptions().corner_angle
    if corner_angle is not None:
        angle = _comparison_options(corner_angle, {})["corner_angle"]
    return np.asarray(_core.find_corners(as_rows("polyline", polyline, 2), angle), dtype=np.int64)


#: interval kinds: what the deviation beyond the tolerance means
INTERVAL_KINDS = {
    "material_left": "material left",
    "removed": "removed too much",
    "not_reachable": "not reachable by a probe of radius r",
}


def _interval_dict(interval, with_points: bool = False) -> dict:
    reachable = bool(getattr(interval, "reachable", True))
    kind = ("material_left" if interval.peak > 0 else "removed") if reachable else "not_reachable"
    values = {
        "kind": kind,
        "start": float(interval.start),
        "end": float(interval.end),
        "peak": float(interval.peak),
        "peak_station": float(interval.peak_station),
    }
    if with_points:
        values["length"] = float(interval.end - interval.start)
        values["start_point"] = [float(interval.start_y), float(interval.start_z)]
        values["end_point"] = [float(interval.end_y), float(interval.end_z)]
    return values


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
    ``max_normal_distance`` [m], ``merge_gap`` [m], ``material_side`` (``"below"``, ``"above"``,
    ``"right"``, ``"left"``), ``probe_radius`` [m] (the tool's radius: intervals inside a stretch
    of the target it cannot touch are of kind ``"not_reachable"``, not material left).
    Returns ``station`` (N,) [m] along the target, ``point`` (N, 2), ``normal`` (N, 2) towards
    free space, ``deviation`` (N,) [m] (NaN where the normal misses the recovered contour),
    ``intervals`` (see deviation_intervals, plus ``length``, ``start_point`` and ``end_point``
    [y, z]), ``unreachable`` (stretch dicts, see :func:`stretch_dict`), ``tolerance``,
    ``probe_radius``.
    """
    built = target_options(**options)
    result = _core.deviation_along_target(as_rows("recovered", recovered, 2), as_rows("target", target, 2), built)
    return {
        "station": np.array(result.station),
        "point": np.array(result.point),
        "normal": np.array(result.normal),
        "deviation": np.array(result.deviation),
        "intervals": [_interval_dict(interval, with_points=True) for interval in result.intervals],
        "unreachable": [stretch_dict(stretch) for stretch in result.unreachable],
        "probe_radius": built.probe_radius,
        "material_side": built.material_side.name,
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


from psdtrace._callable import make_callable  # noqa: E402  psdtrace.metrics(contour, truth) runs contour_metrics()

make_callable(__name__, "contour_metrics")
