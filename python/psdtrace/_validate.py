"""Shape checks at the Python boundary (the C++ core checks values)."""

from __future__ import annotations

import numpy as np


def as_rows(name: str, array, columns: int, dtype=np.float64) -> np.ndarray:
    """Return ``array`` as a C-contiguous ``(N, columns)`` array of ``dtype``.

    Raises ValueError naming ``name`` when the shape is wrong and TypeError when the values are
    not numbers.
    """
    values = np.asarray(array)
    if values.dtype.kind not in "biuf":
        raise TypeError(f"{name} must be a numeric array (got dtype {values.dtype})")
    if values.ndim != 2 or values.shape[1] != columns:
        raise ValueError(f"{name} must have shape (N, {columns}) (got {values.shape})")
    return np.ascontiguousarray(values, dtype=dtype)
