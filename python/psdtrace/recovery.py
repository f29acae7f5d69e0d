"""Contour recovery. For now: arc-length resampling (C++ ``recovery`` area)."""

from __future__ import annotations

import numpy as np

from psdtrace import _core
from psdtrace._validate import as_rows


def arc_length(points) -> np.ndarray:
    """Cumulative arc length ``(N,)`` [m] at each point of a polyline ``(N, 2)``."""
    return np.asarray(_core.arc_length(as_rows("points", points, 2)))


def resample(points, spacing: float | None = None, count: int | None = None) -> np.ndarray:
    """The polyline ``(N, 2)`` [m] resampled evenly in arc length, both ends kept.

    Give exactly one of ``spacing`` [m] (``ceil(L / spacing) + 1`` points, so the actual
    spacing is at most ``spacing``) or ``count`` (number of points, >= 2).
    """
    if (spacing is None) == (count is None):
        raise ValueError("give exactly one of spacing or count")
    rows = as_rows("points", points, 2)
    if count is not None:
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)):
            raise ValueError(f"count must be an integer (got {count!r})")
        return _core.resample_by_count(rows, int(count))
    return _core.resample_by_spacing(rows, float(spacing))
