"""Contour files: CSV with header ``y,z`` (metres), one point per row, in path order."""

from __future__ import annotations

import csv
import os

import numpy as np


def read_contour_csv(path: str | os.PathLike) -> np.ndarray:
    """Points ``(N, 2)`` [m] of a contour CSV with header ``y,z`` (extra columns are ignored)."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{path}: no such contour file")
    with open(path, newline="", encoding="utf-8") as handle:
        reader = csv.reader(handle)
        try:
            header = [name.strip() for name in next(reader)]
        except StopIteration:
            raise ValueError(f"{path}: empty file, expected a header 'y,z'") from None
        missing = [name for name in ("y", "z") if name not in header]
        if missing:
            raise ValueError(f"{path}: missing column {missing[0]!r} (header must contain y,z; got {','.join(header)})")
        columns = [header.index("y"), header.index("z")]
        rows = []
        for line_number, row in enumerate(reader, start=2):
            if not row or all(not cell.strip() for cell in row):
                continue
            try:
                rows.append([float(row[columns[0]]), float(row[columns[1]])])
            except (ValueError, IndexError):
                raise ValueError(f"{path}:{line_number}: expected two numbers y,z (got {','.join(row)})") from None
    points = np.asarray(rows, dtype=float).reshape(-1, 2)
    if len(points) < 2:
        raise ValueError(f"{path}: a contour needs at least 2 points (got {len(points)})")
    if not np.all(np.isfinite(points)):
        raise ValueError(f"{path}: contour coordinates must be finite")
    return points


def write_contour_csv(path: str | os.PathLike, points) -> None:
    """Write ``(N, 2)`` points [m] as CSV with header ``y,z``."""
    points = np.asarray(points, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2:
        raise ValueError(f"points must have shape (N, 2) (got {points.shape})")
    with open(os.fspath(path), "w", encoding="utf-8", newline="") as handle:
        handle.write("y,z\n")
        for y, z in points:
            handle.write(f"{y:.9g},{z:.9g}\n")
