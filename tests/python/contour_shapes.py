"""Test contours beyond the paper's two (ramps, bumps, stairs, mixed slopes): polylines (N, 2)
[m] over y in [-0.11, 0.11], written as CSV for a [contour] file = ... config."""

from __future__ import annotations

import numpy as np


def ramps() -> np.ndarray:
    """Up a 25 deg ramp, a plateau, down a 20 deg ramp."""
    return np.array([[0.11, -0.01], [0.05, -0.01], [0.02, 0.004], [-0.02, 0.004], [-0.055, -0.0087], [-0.11, -0.0087]])


def bumps() -> np.ndarray:
    """Two Gaussian bumps of 12 and 8 mm and a dip."""
    y = np.linspace(0.11, -0.11, 441)
    z = (0.012 * np.exp(-((y - 0.05) / 0.015) ** 2) + 0.008 * np.exp(-((y + 0.04) / 0.012) ** 2)
         - 0.006 * np.exp(-((y - 0.0) / 0.01) ** 2))
    return np.column_stack([y, z])


def stairs() -> np.ndarray:
    """Three 90 deg steps up of 8 mm, 40 mm treads, then a 90 deg step down of 16 mm."""
    points = [[0.11, -0.012]]
    z = -0.012
    for y in (0.06, 0.02):
        points += [[y, z], [y, z + 0.008]]
        z += 0.008
    points += [[-0.03, z], [-0.03, z - 0.016], [-0.11, z - 0.016]]
    return np.array(points)


def mixed() -> np.ndarray:
    """Slopes of +30, -15, +10 and -35 deg between flats."""
    y = [0.11, 0.07, 0.05, 0.02, -0.01, -0.03, -0.05, -0.065, -0.11]
    z = [-0.01, -0.01, 0.0015, -0.0065, -0.0065, -0.003, -0.003, -0.0135, -0.0135]
    return np.column_stack([y, z])


SHAPES = {"ramps": ramps, "bumps": bumps, "stairs": stairs, "mixed": mixed}


def write(path, points) -> str:
    np.savetxt(path, points, delimiter=",", header="y,z", comments="")
    return str(path)
